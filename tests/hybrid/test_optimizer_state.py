"""Optimizer state is plain data: exact round trips (JSON, pickle, deepcopy), validated loads,
tampered states refused without running anything, caps on ask and bounds."""

import base64
import copy
import json
import os
import pickle

import numpy as np
import pytest

import hybrid
from hybrid.base import MAX_ASK, Outcome
from hybrid.landscapes import make_landscape
from tests.fault_helpers import checkout_env
from tests.hybrid.asks_helpers import assert_same_asks, drive


def flat_failure(x, seed=0):
    """Every trial fails alike: pycma's flat-fitness criterion stops it within a generation."""
    return Outcome(False, 0.0)


def json_round_trip(opt):
    return hybrid.restore(json.loads(json.dumps(opt.state_dict(), allow_nan=False)))


@pytest.mark.parametrize("name", ["cmaes", "hybrid"])
@pytest.mark.parametrize("dim,seed,batch", [(2, 0, 3), (3, 1, 7), (5, 2, 16), (10, 3, 4)])
def test_json_state_mid_generation_gives_bit_identical_next_asks(name, dim, seed, batch):
    trial = make_landscape("ball", dim=dim, seed=seed)
    opt = hybrid.make(name, bounds=trial.bounds, seed=seed)
    drive(opt, trial, 6, batch)
    drive(opt, trial, 1, 1)  # mid-generation: one point asked and told
    X = opt.ask(1)  # and one asked, not yet told
    twin, pickled, deep = json_round_trip(opt), pickle.loads(pickle.dumps(opt)), copy.deepcopy(opt)
    for o in (opt, twin, pickled, deep):
        o.tell(X, [trial(X[0])])
    reference = drive(opt, trial, 5, batch)
    for other in (twin, pickled, deep):
        assert_same_asks(reference, drive(other, trial, 5, batch))
    assert opt.status() == twin.status()


def test_state_survives_pycma_stops_and_restarts():
    opt = hybrid.make("hybrid", bounds=[(0.0, 1.0)] * 3, seed=4, popsize=4)
    drive(opt, flat_failure, 5, 3)
    assert opt.cma_restarts >= 2, "pycma should stop on flat fitness and the hybrid restart it"
    twin = json_round_trip(opt)
    assert_same_asks(drive(opt, flat_failure, 5, 3), drive(twin, flat_failure, 5, 3))
    assert opt.status() == twin.status()


def test_a_stopped_cmaes_restores_stopped():
    opt = hybrid.make("cmaes", bounds=[(0.0, 1.0)] * 2, seed=0, popsize=4)
    drive(opt, flat_failure, 10, 4)
    assert opt.stopped
    twin = json_round_trip(opt)
    assert twin.stopped and twin.status() == opt.status()


def walk_keys(value):
    if isinstance(value, dict):
        for k, v in value.items():
            yield k
            yield from walk_keys(v)
    elif isinstance(value, list):
        for v in value:
            yield from walk_keys(v)


@pytest.mark.parametrize("name", ["cmaes", "hybrid"])
def test_state_is_strict_json_without_pickle(name):
    trial = make_landscape("band", dim=3, seed=0)
    opt = hybrid.make(name, bounds=trial.bounds, seed=0)
    drive(opt, trial, 3, 5)
    text = json.dumps(opt.state_dict(), allow_nan=False)  # no NaN/inf literals either
    assert "pickle" not in set(walk_keys(json.loads(text)))
    assert "gASV" not in text  # base64 of a pickle protocol 4 header


# ----- tampered states ---------------------------------------------------------------------
class Payload:
    """Unpickling this runs os.system: the attack a pickle field in a checkpoint allowed."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def cma_state(seed=0):
    trial = make_landscape("ball", dim=3, seed=0)
    opt = hybrid.make("cmaes", bounds=trial.bounds, seed=seed)
    drive(opt, trial, 2, 7)
    return opt, json.loads(json.dumps(opt.state_dict()))


def tamper(state, edit):
    state = copy.deepcopy(state)
    edit(state["state"])
    return state


def test_a_pickle_payload_in_a_checkpoint_is_refused_and_never_runs(tmp_path):
    marker = tmp_path / "ran"
    blob = base64.b64encode(pickle.dumps(Payload(marker))).decode("ascii")
    _, state = cma_state()
    old_format = tamper(
        state,
        lambda s: (
            s.clear(),
            s.update({"pickle": blob, "generation": [], "handed": 0, "told": []}),
        ),
    )
    with pytest.raises(ValueError, match="pickle"):
        hybrid.restore(old_format)
    extra = tamper(state, lambda s: s.update({"pickle": blob}))
    with pytest.raises(ValueError, match="pickle"):
        hybrid.restore(extra)
    hidden = tamper(state, lambda s: s["es"]["es"]["attrs"].update({"sigma": blob}))
    with pytest.raises(ValueError, match="sigma"):
        hybrid.restore(hidden)  # a string where a number must be
    assert not marker.exists()


BAD_EDITS = {
    "unknown engine key": (lambda s: s.update({"extra": 1}), "keys"),
    "foreign class": (
        lambda s: s["es"]["es"]["attrs"]["sm"].update({"object": "os._wrap_close"}),
        "class",
    ),
    "object where data was": (
        lambda s: s["es"]["es"]["attrs"].update(
            {"countiter": {"object": "cma.utilities.utils.BlancClass", "attrs": {}}}
        ),
        "countiter",
    ),
    "method name": (lambda s: s["es"]["es"]["attrs"].update({"ask": 3}), "method"),
    "dunder": (lambda s: s["es"]["es"]["attrs"].update({"__class__": 3}), "__class__"),
    "pycma options (it evaluates their strings)": (
        lambda s: s["es"]["es"]["attrs"].update(
            {"opts": {"dict": [["popsize", "__import__('os').system('true')"]]}}
        ),
        "es.opts",
    ),
    "object dtype": (lambda s: s["es"]["es"]["attrs"]["mean"].update({"ndarray": "|O"}), "dtype"),
    "unknown tag": (lambda s: s["es"]["es"]["attrs"].update({"sigma": {"eval": "1"}}), "sigma"),
    "bad bit generator": (
        lambda s: s["rng"].update({"bit_generator": "RandomState"}),
        "bit_generator",
    ),
    "NaN mean": (
        lambda s: s["es"]["es"]["attrs"]["mean"].update({"data": [{"float": "nan"}] * 3}),
        "mean",
    ),
    "wrong mean size": (
        lambda s: s["es"]["es"]["attrs"]["mean"].update({"shape": [2], "data": [0.5, 0.5]}),
        "mean",
    ),
    "handed beyond generation": (lambda s: s.update({"handed": 99}), "handed"),
    "generation of the wrong dim": (lambda s: s.update({"generation": [[0.5]]}), "generation"),
    "told not an outcome": (
        lambda s: s.update({"handed": 1, "told": [{"success": "yes"}], "generation": [[0.5] * 3]}),
        "told",
    ),
    "other format": (lambda s: s["es"].update({"format": "pycma-attributes-0"}), "format"),
    "other pycma": (lambda s: s["es"].update({"pycma": "3.0.0"}), "pycma '3.0.0'"),
}


@pytest.mark.parametrize("what", sorted(BAD_EDITS))
def test_a_tampered_cma_state_gives_a_clear_value_error(what):
    edit, match = BAD_EDITS[what]
    _, state = cma_state()
    with pytest.raises(ValueError, match=match):
        hybrid.restore(tamper(state, edit))


# ----- the base class's validation ---------------------------------------------------------
@pytest.mark.parametrize(
    "field,value,match",
    [
        ("n_told", -5, "n_told"),
        ("n_told", 2.5, "n_told"),
        ("n_told", "7", "n_told"),
        ("best", [[0.1, 0.2], 1.0], "best"),
        ("best", [[0.1, float("nan"), 0.2], 1.0], "best"),
        ("best", [[0.1, 0.2, 0.3], float("inf")], "best"),
        ("best", [[5.0, 0.2, 0.3], 1.0], "bounds"),
        ("best", "x", "best"),
        ("state", None, "state"),
    ],
)
@pytest.mark.parametrize("name", ["random", "cmaes", "qarl", "hybrid"])
def test_restore_validates_the_base_fields(name, field, value, match):
    opt = hybrid.make(name, bounds=[(0.0, 1.0)] * 3, seed=0)
    X = opt.ask(4)
    opt.tell(X, [Outcome(True, 1.0)] * 4)
    state = json.loads(json.dumps(opt.state_dict()))
    state[field] = value
    with pytest.raises(ValueError, match=match):
        hybrid.restore(state)


@pytest.mark.parametrize("name", ["random", "cmaes", "qarl", "hybrid"])
@pytest.mark.parametrize("inner", [{}, {"rng": 5}, [1, 2]])
def test_a_malformed_inner_state_is_a_value_error(name, inner):
    state = json.loads(json.dumps(hybrid.make(name, bounds=[(0.0, 1.0)] * 2, seed=0).state_dict()))
    state["state"] = inner
    with pytest.raises(ValueError, match="state"):
        hybrid.restore(state)


def test_outcome_pickles_and_deep_copies():
    o = Outcome(True, 0.5, {"speed": 1.0, "nested": {"a": [1, 2]}})
    for twin in (pickle.loads(pickle.dumps(o)), copy.deepcopy(o), copy.copy(o)):
        assert twin == o and dict(twin.metrics) == dict(o.metrics)
        with pytest.raises(TypeError):
            twin.metrics["speed"] = 2.0  # still read-only


@pytest.mark.parametrize("name", sorted(n for n in hybrid.available() if not n.startswith("test")))
def test_every_optimizer_pickles_and_deep_copies_mid_generation(name):
    trial = make_landscape("ball", dim=3, seed=1)
    opt = hybrid.make(name, bounds=trial.bounds, seed=2)
    drive(opt, trial, 3, 5)
    drive(opt, trial, 1, 2)
    twins = [pickle.loads(pickle.dumps(opt)), copy.deepcopy(opt)]
    reference = drive(opt, trial, 4, 5)
    for twin in twins:
        assert_same_asks(reference, drive(twin, trial, 4, 5))


@pytest.mark.parametrize("name", ["random", "cmaes", "qarl", "hybrid"])
def test_ask_caps_n_with_a_message(name):
    opt = hybrid.make(name, bounds=[(0.0, 1.0)] * 2, seed=0)
    with pytest.raises(ValueError, match=f"{MAX_ASK + 1}.*at most"):
        opt.ask(MAX_ASK + 1)
    assert opt.ask(3).shape == (3, 2)  # the refusal left it usable


@pytest.mark.parametrize(
    "bounds,match",
    [
        ([(-1e308, 1e308)], "within"),
        ([(0.0, 1e13)], "within"),
        ([(0.0, float("inf"))], "finite"),
        ([(1.0, 1.0 + 1e-12)], "span"),
        ([(1e6, 1e6 + 1e-5)], "span"),
        ([(1.0, 0.0)], r"^bounds\[0\] = \(1\.0, 0\.0\): expected lo < hi$"),
        ([(0.0, 1.0), (2, 2)], r"^bounds\[1\] = \(2\.0, 2\.0\): expected lo < hi$"),
    ],
)
def test_bounds_must_be_finite_and_of_a_sane_span(bounds, match):
    with pytest.raises(ValueError, match=match):
        hybrid.make("cmaes", bounds=bounds, seed=0)


def test_wide_but_sane_bounds_ask_finite_points():
    opt = hybrid.make("cmaes", bounds=[(-1e11, 1e11), (0.0, 1e-3)], seed=0)
    X = opt.ask(8)
    assert np.all(np.isfinite(X))


_ACROSS_PROCESSES = """
import json, sys
import numpy as np
import hybrid
from hybrid import Outcome

def tell(opt):
    X = opt.ask(4)
    opt.tell(X, [Outcome(False, float(3 - ((x - 0.3) ** 2).sum()), {}) for x in X])
    return X

opt = hybrid.make(NAME, bounds=[(0.0, 1.0)] * 4, seed=0)
opt.configure(budget=64, batch_size=4)
if sys.argv[1] == "save":
    tell(opt)  # half of pycma's generation of 8: the state holds asked, untold solutions
    json.dump(opt.state_dict(), open(sys.argv[2], "w"))
else:
    opt.load_state_dict(json.load(open(sys.argv[2])))
print(json.dumps([tell(opt).tolist() for _ in range(3)]))
"""


@pytest.mark.parametrize("name", ["cmaes", "hybrid"])
def test_a_state_saved_by_one_process_asks_the_same_points_in_another(name, tmp_path):
    """pycma keys its solutions by a hash Python salts per process: a state loaded by another
    process (another hash seed) must still give the asks of the run that never stopped."""
    import subprocess
    import sys

    script, state = tmp_path / "run.py", tmp_path / "state.json"
    script.write_text(_ACROSS_PROCESSES.replace("NAME", repr(name)))

    def asks(mode: str, hash_seed: str) -> list:
        env = checkout_env(PYTHONHASHSEED=hash_seed)  # this checkout, not an installed one
        out = subprocess.run(
            [sys.executable, str(script), mode, str(state)],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        return json.loads(out.stdout.strip().splitlines()[-1])

    uninterrupted = asks("save", "1")
    assert asks("load", "2") == uninterrupted


def test_runaway_sizes_are_refused_naming_them():
    from hybrid.runner import RunConfig, max_n_jobs

    with pytest.raises(ValueError, match="popsize=100000: expected None or an int in"):
        hybrid.make("cmaes", bounds=[(0.0, 1.0)] * 2, seed=0, popsize=100_000)
    with pytest.raises(ValueError, match=f"n_jobs={max_n_jobs() + 1}: expected at most"):
        RunConfig(budget=4, batch_size=1, n_jobs=max_n_jobs() + 1, seed=0)
    # a cluster's workers are not this machine's cores
    RunConfig(budget=4, batch_size=1, n_jobs=max_n_jobs() + 1, seed=0, backend="ray")
