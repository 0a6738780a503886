import numpy as np
import pytest

from som import SOM, SOMConfig
from som.schedules import decay_factor, decayed, neighbourhood


def test_defaults_are_valid_and_initial_radius_is_half_the_largest_side():
    config = SOMConfig()
    assert config.initial_radius((5, 5, 5)) == 2.5
    assert config.initial_radius((8, 2)) == 4.0
    assert config.initial_radius((1,)) == config.radius_final  # never below the final radius


@pytest.mark.parametrize(
    "field, value, fragment",
    [
        ("learning_rate", 0.0, "learning_rate=0.0"),
        ("learning_rate", 1.5, "(0, 1]"),
        ("learning_rate", float("nan"), "finite"),
        ("learning_rate_final", 0.9, "learning_rate_final=0.9"),
        ("radius_final", 0.0, "radius_final=0.0"),
        ("radius", 0.1, "radius=0.1"),
        ("decay_steps", -1.0, "decay_steps=-1.0"),
        ("history", 0, "history=0"),
        ("learning_rate", "0.5", "expected a finite number"),
    ],
)
def test_bad_fields_raise_naming_the_value(field, value, fragment):
    with pytest.raises(ValueError, match=fragment.replace("(", r"\(").replace("]", r"\]")):
        SOMConfig(**{field: value})


@pytest.mark.parametrize(
    "field, value, valid",
    [
        ("decay", "cosine", ["exponential", "inverse", "linear"]),
        ("neighbourhood", "mexican", ["bubble", "gaussian"]),
    ],
)
def test_choices_by_name_list_the_valid_names(field, value, valid):
    with pytest.raises(ValueError) as err:
        SOMConfig(**{field: value})
    assert repr(value) in str(err.value)
    assert str(valid) in str(err.value)


def test_bad_init_lists_valid_names():
    with pytest.raises(ValueError, match=r"init='pca'.*\['grid', 'uniform'\]"):
        SOM((2, 2), 2, init="pca")


def test_config_is_frozen():
    config = SOMConfig()
    with pytest.raises(AttributeError):
        config.learning_rate = 0.1  # type: ignore[misc]


def test_config_dict_round_trip_and_unknown_fields():
    config = SOMConfig(learning_rate=0.3, radius=3.0, decay="linear", neighbourhood="bubble")
    assert SOMConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ValueError, match="unknown SOMConfig fields \\['sigma'\\]"):
        SOMConfig.from_dict({"sigma": 1.0})


def test_decay_factors():
    assert decay_factor("inverse", 0.0) == 1.0
    assert decay_factor("inverse", 1.0) == 0.5
    assert decay_factor("exponential", 2.0) == pytest.approx(np.exp(-2.0))
    assert decay_factor("linear", 0.25) == 0.75
    assert decay_factor("linear", 3.0) == 0.0
    # inverse with final 0 is gamma0 / (1 + k / T)
    assert decayed(0.5, 0.0, "inverse", 300, 100.0) == pytest.approx(0.5 / 4.0)
    # every decay starts at the initial value and never goes below the final value
    for name in ("inverse", "exponential", "linear"):
        assert decayed(2.5, 0.5, name, 0, 10.0) == 2.5
        values = [decayed(2.5, 0.5, name, k, 10.0) for k in range(0, 200, 5)]
        assert all(a >= b for a, b in zip(values, values[1:]))
        assert min(values) >= 0.5


def test_neighbourhood_kernels():
    sq = np.array([0.0, 1.0, 4.0])
    np.testing.assert_allclose(neighbourhood("gaussian", sq, 1.0), np.exp(-sq / 2.0))
    np.testing.assert_array_equal(neighbourhood("bubble", sq, 1.0), [1.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="'ring'"):
        neighbourhood("ring", sq, 1.0)


def test_numeric_fields_are_stored_as_floats():
    config = SOMConfig(learning_rate=1, radius=3, radius_final=1, decay_steps=50)
    assert all(
        type(getattr(config, name)) is float
        for name in (
            "learning_rate",
            "learning_rate_final",
            "radius",
            "radius_final",
            "decay_steps",
        )
    )
