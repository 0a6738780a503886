import json
import pickle

import numpy as np
import pytest

from som import SOM, SOMConfig


def trained_map():
    m = SOM((3, 4), dim=3, seed=11, config=SOMConfig(decay="exponential", neighbourhood="bubble"))
    for x in np.random.default_rng(0).random((40, 3)):
        m.update(x, reward=0.1 + 2.4 * x[1])
    return m


def assert_same(a, b):
    np.testing.assert_array_equal(a.weights, b.weights)
    np.testing.assert_array_equal(a.grid, b.grid)
    np.testing.assert_array_equal(a.displacements, b.displacements)
    assert (a.shape, a.dim, a.seed, a.init, a.steps, a.config) == (
        b.shape,
        b.dim,
        b.seed,
        b.init,
        b.steps,
        b.config,
    )


def test_state_dict_is_json_and_round_trips_exactly(tmp_path):
    m = trained_map()
    path = tmp_path / "som.json"
    path.write_text(json.dumps(m.state_dict()))
    restored = SOM.from_state_dict(json.loads(path.read_text()))
    assert_same(m, restored)


def test_state_dict_holds_plain_lists():
    state = trained_map().state_dict()
    assert isinstance(state["weights"], list) and isinstance(state["weights"][0][0], float)
    assert isinstance(state["displacements"], list)


def test_from_state_dict_accepts_arrays():
    m = trained_map()
    state = m.state_dict()
    state["weights"] = np.array(state["weights"])
    state["displacements"] = np.array(state["displacements"])
    assert_same(m, SOM.from_state_dict(state))


def test_restored_map_continues_identically():
    m = trained_map()
    restored = SOM.from_state_dict(json.loads(json.dumps(m.state_dict())))
    for x in np.random.default_rng(1).random((20, 3)):
        assert m.update(x, 1.3) == restored.update(x, 1.3)
    assert_same(m, restored)


def test_pickle_round_trip():
    m = trained_map()
    restored = pickle.loads(pickle.dumps(m))
    assert_same(m, restored)
    assert not restored.grid.flags.writeable
    assert restored.update([0.1, 0.2, 0.3]) == m.update([0.1, 0.2, 0.3])


@pytest.mark.parametrize(
    "change, fragment",
    [
        ({"weights": [[0.5, 0.5, 0.5]]}, r"shape \(1, 3\); expected \(12, 3\)"),
        ({"weights": np.full((12, 3), 1.5)}, "outside the unit box"),
        ({"steps": -2}, "steps=-2"),
        ({"config": {"decay": "fast"}}, "decay='fast'"),
    ],
)
def test_bad_state_is_rejected(change, fragment):
    state = trained_map().state_dict()
    state.update(change)
    with pytest.raises(ValueError, match=fragment):
        SOM.from_state_dict(state)


def test_missing_keys_are_named():
    with pytest.raises(ValueError, match=r"missing keys \['steps', 'weights'\]"):
        SOM.from_state_dict({"shape": [2], "dim": 1})


def test_load_state_dict_continues_in_place_like_from_state_dict():
    from som import SOM, AdaptiveReward

    a = SOM((3, 3), 2, seed=1)
    a.update([0.2, 0.7], 0.5)
    b = SOM((3, 3), 2, seed=9)
    b.load_state_dict(a.state_dict())
    assert b.state_dict() == a.state_dict()
    r = AdaptiveReward(0.1, 2.5)
    r(0.3)
    s = AdaptiveReward(0.2, 1.0)
    s.load_state_dict(r.state_dict())
    assert s.state_dict() == r.state_dict() and s(0.5) == r(0.5)


def test_a_large_seed_survives_the_state_exactly():
    from som import SOM

    m = SOM((3, 3), 2, seed=2**60 + 1)
    assert SOM.from_state_dict(m.state_dict()).seed == 2**60 + 1
    state = {**m.state_dict(), "seed": 2.5}
    with pytest.raises(ValueError, match="seed=2.5 must be an integer >= 0"):
        SOM.from_state_dict(state)
