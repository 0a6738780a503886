"""The shipped peers (hybrid.peers): Optuna and Nevergrad adapters, when their extra is installed."""

import json
import warnings

import pytest

import hybrid
from hybrid import peers, registry
from hybrid.landscapes import make_landscape
from hybrid.runner import RunConfig, run
from hybrid.testing import assert_optimizer_contract, contract_trial


def factory_for(name, **options):
    return lambda bounds, seed: hybrid.make(name, bounds=bounds, seed=seed, **options)


def needs(*modules):
    for m in modules:
        pytest.importorskip(m)


PEER_MODULES = {
    "optuna_tpe": ("optuna",),
    "optuna_cmaes": ("optuna", "cmaes"),
    "nevergrad": ("nevergrad",),
}


@pytest.mark.parametrize("name", sorted(PEER_MODULES))
def test_peer_passes_the_contract(name):
    needs(*PEER_MODULES[name])
    assert name in hybrid.available() and name in peers.installed()
    assert_optimizer_contract(factory_for(name))


@pytest.mark.parametrize("name", sorted(PEER_MODULES))
def test_peer_run_is_a_function_of_the_seed_and_resumes_exactly(name, tmp_path):
    needs(*PEER_MODULES[name])
    land = make_landscape("ball", 3, seed=2)

    def go(seed, out=None, budget=40):
        config = RunConfig(
            budget=budget, batch_size=8, seed=seed, backend="sequential", out_dir=out
        )
        return [
            r["x"]
            for r in run(
                hybrid.make(name, bounds=land.bounds, seed=seed), land, config, progress=False
            ).records
        ]

    assert go(3) == go(3) != go(4)
    full = go(3, tmp_path / "full")
    go(3, tmp_path / "cut", budget=16)
    manifest = json.loads((tmp_path / "cut" / "manifest.json").read_text())
    manifest["identity"]["budget"] = 40
    (tmp_path / "cut" / "manifest.json").write_text(json.dumps(manifest))
    config = RunConfig(
        budget=40, batch_size=8, seed=3, backend="sequential", out_dir=tmp_path / "cut"
    )
    resumed = run(
        hybrid.make(name, bounds=land.bounds, seed=3), land, config, resume=True, progress=False
    )
    assert [r["x"] for r in resumed.records] == full


def test_peer_options_are_validated():
    needs("optuna", "nevergrad")
    with pytest.raises(ValueError, match=r"n_startup_trials=-1: expected an int >= 0"):
        hybrid.make("optuna_tpe", bounds=[(0, 1)], n_startup_trials=-1)
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['sigma'\].*valid: n_startup"):
        hybrid.make("optuna_tpe", bounds=[(0, 1)], sigma=0.3)
    with pytest.raises(ValueError, match="optimizer='NoSuchOpt' is not a Nevergrad optimizer"):
        hybrid.make("nevergrad", bounds=[(0, 1)], optimizer="NoSuchOpt")


def test_nevergrad_is_sized_by_the_plan():
    needs("nevergrad")
    opt = hybrid.make("nevergrad", bounds=[(0, 1)] * 3, seed=0, optimizer="CMA")
    opt.configure(budget=24, batch_size=6)
    opt.ask(6)
    assert (opt.library.budget, opt.library.num_workers) == (24, 6)
    unplanned = hybrid.make("nevergrad", bounds=[(0, 1)] * 3, seed=0)
    unplanned.ask(3)
    assert (unplanned.library.budget, unplanned.library.num_workers) == (None, 3)


def test_nevergrad_silences_pycma_injection_warnings_only_around_its_calls():
    needs("nevergrad", "cma")
    from cma.evolution_strategy import InjectionWarning

    land = make_landscape("ball", 3, seed=0)
    opt = hybrid.make("nevergrad", bounds=land.bounds, seed=0)
    opt.configure(budget=40, batch_size=4)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(10):
            X = opt.ask(4)
            opt.tell(X, [land(x) for x in X])
        hybrid.restore(json.loads(json.dumps(opt.state_dict())))  # the replay
        warnings.warn("outside the adapter", InjectionWarning)
    injections = [str(w.message) for w in caught if issubclass(w.category, InjectionWarning)]
    assert injections == ["outside the adapter"]


@pytest.mark.filterwarnings(
    "ignore::pytest.PytestUnraisableExceptionWarning"
)  # nevergrad's __del__
def test_a_sequential_nevergrad_optimizer_is_refused_when_made_before_any_trial():
    needs("nevergrad")
    with pytest.raises(ValueError, match="'Cobyla' runs sequentially"):
        hybrid.make("nevergrad", bounds=[(0, 1)] * 3, seed=0, optimizer="Cobyla")


def test_optuna_is_told_the_rank_score():
    needs("optuna")
    opt = hybrid.make("optuna_tpe", bounds=[(0.0, 1.0)] * 3, seed=0)
    X = opt.ask(4)
    outcomes = contract_trial(opt, X)
    opt.tell(X, outcomes)
    values = [t.value for t in opt.library.trials]
    assert values == [hybrid.rank_score(o) for o in outcomes]


def test_a_missing_library_is_not_listed_and_make_says_what_to_install(monkeypatch):
    monkeypatch.setattr(registry, "_LAZY", dict(registry._LAZY))
    registry.register_lazy(
        "needs_nothing_here", "hybrid.no_such_module", ("no_such_library_xyz",), peers.INSTALL
    )
    assert "needs_nothing_here" not in hybrid.available()
    with pytest.raises(
        ValueError,
        match=r"'needs_nothing_here' needs no_such_library_xyz, "
        r"which is not installed: pip install ",
    ):
        hybrid.make("needs_nothing_here", bounds=[(0, 1)])
