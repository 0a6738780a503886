"""--quick is a preset: an option given with it keeps the value given (never silently capped)."""

import pytest

from studies import atlas, design, nao, nao_gait, slopes
from studies.lib import common


def settings_of(study, *argv):
    args, _ = common.parse_study_args(study.build_parser(), list(argv))
    return study.settings(args), args


@pytest.mark.parametrize(
    "study, preset",
    [(atlas, 8), (nao, 6), (slopes, 4), (design, 2), (nao_gait, 2)],
    ids=lambda s: str(s),
)
def test_an_explicit_budget_wins_over_the_quick_preset(study, preset):
    assert settings_of(study, "--quick")[0]["budget"] == preset
    assert settings_of(study, "--quick", "--budget", "20")[0]["budget"] == 20
    assert settings_of(study, "--quick", "--budget", "1")[0]["budget"] == 1


@pytest.mark.parametrize("study", [atlas, nao, slopes])
def test_an_explicit_duration_wins_over_the_quick_preset(study):
    assert settings_of(study, "--quick")[0]["duration_s"] == 3.0
    assert settings_of(study, "--quick", "--duration", "20")[0]["duration_s"] == 20.0


def test_the_other_quick_presets_keep_explicit_values():
    cfg, _ = settings_of(atlas, "--quick", "--probe", "100")
    assert cfg["probe"] == 100
    cfg, _ = settings_of(nao, "--quick", "--seeds", "0-3", "--neuron-eval", "trial")
    assert cfg["seeds"] == [0, 1, 2, 3] and cfg["neuron_eval"] == "trial"
    assert settings_of(nao, "--quick")[0]["neuron_eval"] == "nearest"
    cfg, args = settings_of(slopes, "--quick", "--repeats", "5", "--pattern-checks", "3")
    switching = slopes.switching_settings(args, True)
    assert switching["repeats"] == 5 and switching["pattern_checks"] == 3
    assert slopes.switching_settings(settings_of(slopes, "--quick")[1], True)["repeats"] == 2
    assert settings_of(design, "--quick", "--batch-size", "8")[0]["batch_size"] == 8
    cfg, _ = settings_of(nao_gait, "--quick", "--duration", "20", "--batch-size", "4")
    assert (cfg["duration_s"], cfg["batch_size"], cfg["check_duration_s"]) == (20.0, 4, 2.0)


def test_the_options_given_are_not_a_stored_setting():
    _, args = settings_of(atlas, "--quick", "--budget", "20")
    assert "budget" in getattr(args, common.EXPLICIT)
    assert common.EXPLICIT not in common._arguments(args)
