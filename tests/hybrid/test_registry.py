"""Registry and input validation of the plugin API."""

import numpy as np
import pytest

import hybrid
from hybrid import Outcome, registry
from hybrid.optimizers.random_search import RandomSearch


@pytest.fixture
def clean_registry(monkeypatch):
    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))


def test_duplicate_name_is_refused(clean_registry):
    with pytest.raises(ValueError, match="'random' is already registered"):
        hybrid.register("random")(type("Other", (RandomSearch,), {}))


def test_register_needs_an_optimizer_subclass(clean_registry):
    with pytest.raises(TypeError, match="Optimizer subclass"):
        hybrid.register("not_an_optimizer")(dict)


def test_registered_plugin_is_made_and_listed(clean_registry):
    hybrid.register("my_random")(type("MyRandom", (RandomSearch,), {}))
    assert "my_random" in hybrid.available()
    assert hybrid.make("my_random", bounds=[(0, 1)], seed=0).ask(2).shape == (2, 1)


def test_unknown_optimizer_lists_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown optimizer 'nope'; valid: .*cmaes.*qarl"):
        hybrid.make("nope", bounds=[(0, 1)])


def test_unknown_option_lists_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['sigma'\].*valid: sigma0"):
        hybrid.make("cmaes", bounds=[(0, 1)], sigma=0.3)


@pytest.mark.parametrize("bounds", [[(1.0, 1.0)], [(0, 1), (2, 1)], [(0, np.inf)], [0, 1], []])
def test_bad_bounds_are_refused(bounds):
    with pytest.raises(ValueError, match="bounds"):
        hybrid.make("random", bounds=bounds)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "0"])
def test_bad_seed_is_refused(seed):
    with pytest.raises(ValueError, match="seed"):
        hybrid.make("random", bounds=[(0, 1)], seed=seed)


@pytest.mark.parametrize("n", [0, -2, 1.0, True])
def test_bad_ask_count_is_refused(n):
    with pytest.raises(ValueError, match="positive int"):
        hybrid.make("random", bounds=[(0, 1)]).ask(n)


def test_restore_refuses_foreign_data():
    with pytest.raises(ValueError, match="state_dict"):
        hybrid.restore({"weights": [1, 2]})


def test_tell_refuses_non_outcomes():
    opt = hybrid.make("random", bounds=[(0, 1)])
    X = opt.ask(1)
    with pytest.raises(TypeError, match="hybrid.Outcome"):
        opt.tell(X, [(True, 1.0)])


@pytest.mark.parametrize("name", sorted(n for n in hybrid.available() if not n.startswith("test")))
@pytest.mark.parametrize("X", [[], np.empty((0, 2))])
def test_an_empty_tell_is_refused_in_one_line(name, X):
    opt = hybrid.make(name, bounds=[(0, 1)] * 2, seed=0)
    with pytest.raises(ValueError, match="and no outcomes: expected at least one point") as info:
        opt.tell(X, [])
    assert "\n" not in str(info.value)
    assert opt.tell(opt.ask(2), [Outcome(True, 1.0)] * 2) is None  # still usable


@pytest.mark.parametrize(
    "bounds, match",
    [
        ([(0.0, 1.0), (0.0,)], r"pairs, but bounds\[1\] = \(0.0,\)"),
        ([(0.0, 1.0), (0.0, 1.0, 2.0)], r"but bounds\[1\] = \(0.0, 1.0, 2.0\)"),
        ([(0.0, 1.0), ("a", 1.0)], r"but bounds\[1\] = \('a', 1.0\)"),
        ([0.0, 1.0], r"but bounds\[0\] = 0.0"),
    ],
)
def test_ragged_bounds_are_refused_naming_the_entry(bounds, match):
    with pytest.raises(ValueError, match=match):
        hybrid.make("cmaes", bounds=bounds, seed=0)


@pytest.mark.parametrize(
    "args, match",
    [
        ((True, "1.5"), "Outcome.reward must be a real number, got '1.5'"),
        ((True, True), "Outcome.reward must be a real number, got True"),
        ((True, 1.0, "fast"), "Outcome.metrics must be a mapping of metric names to values"),
        ((True, 1.0, None), "Outcome.metrics must be a mapping"),
    ],
)
def test_a_bad_outcome_is_refused_in_one_line(args, match):
    with pytest.raises(TypeError, match=match):
        Outcome(*args)
    assert Outcome(True, np.float32(1.5), {"status": "ok"}).metrics["status"] == "ok"  # a text


BUILT_INS = ["cmaes", "hybrid", "qarl", "random"]


@pytest.mark.parametrize("name", BUILT_INS)
def test_every_option_is_listed_with_its_default_and_doc(name):
    listed = hybrid.options(name)
    opt = hybrid.make(name, bounds=[(0, 1)] * 2)
    assert {o.name: o.default for o in listed} == opt.options()
    assert all(o.doc for o in listed)


@pytest.mark.parametrize("name", BUILT_INS)
def test_the_signature_shows_the_declared_options(name):
    import inspect

    params = inspect.signature(hybrid.registry.get(name)).parameters
    declared = {o.name: o.default for o in hybrid.options(name)}
    keyword = {p.name: p.default for p in params.values() if p.kind is p.KEYWORD_ONLY}
    assert keyword == declared


def test_the_hybrids_defaults_depart_from_qarls_only_where_declared():
    qarl = {o.name: o.default for o in hybrid.options("qarl")}
    mixed = {o.name: o.default for o in hybrid.options("hybrid")}
    departures = {k for k in qarl if qarl[k] != mixed[k]}
    assert departures == {"failure_reward", "explore", "target_success_ratio"}


def test_a_preset_replaces_only_the_options_left_at_their_defaults():
    opt = hybrid.make(
        "qarl", bounds=[(0, 1)] * 2, preset="paper", explore="maps", sampling="near_success"
    )
    assert opt.config.sampling == "uniform"  # the default value counts as left alone
    assert opt.config.success_map_init == "omega"


def test_a_plugin_with_keyword_options_is_still_read(clean_registry):
    class Keyword(RandomSearch):
        def __init__(self, bounds, seed=0, *, width=0.5):
            super().__init__(bounds, seed)

    hybrid.register("keyword_plugin")(Keyword)
    assert [o.name for o in hybrid.options("keyword_plugin")] == ["width"]
    with pytest.raises(ValueError, match="valid: width"):
        hybrid.make("keyword_plugin", bounds=[(0, 1)], wide=1)
