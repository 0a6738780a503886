import json

import pytest

from robots.__main__ import main
from tests.robots.trial_helpers import RESULT_KEYS, fake_result


def test_cli_prints_one_json_object(capsys):
    assert main(["--robot", "nao", "--params", "0.5,0.3,0.8", "--duration", "0.3"]) == 0
    out = capsys.readouterr().out.strip()
    result = json.loads(out)  # stdout is exactly one JSON object
    for key in RESULT_KEYS:
        assert key in result
    assert result["time_to_target_s"] is None and "trace" not in result


@pytest.mark.parametrize(
    "argv,message",
    [
        (["--params", "0.5,0.3"], "3 values"),
        (["--params", "0.5,0.3,1.5"], "outside the normalised box"),
        (["--params", "0.5,nan,0.5"], "nan"),
        (["--params", "0.5,0.3,0.8", "--robot", "asimo"], "valid robots"),
        (["--params", "0.5,0.3,0.8", "--terrain", "moon"], "valid"),
        (["--params", "0.5,0.3,0.8", "--space", "bogus"], "valid spaces"),
        (["--params", "0.5,0.3,0.8", "--gait", "magic"], "NAOSettings.gait 'magic' unknown"),
        (
            ["--robot", "compliant", "--space", "report", "--params", "0.1,0.1,0.1,0"]
            + ["--gait", "stepping"],
            "--gait applies to the NAO only",
        ),
        (
            ["--params", "0.5,0.3,0.8", "--settle", "-1"],
            "--settle=-1.0: expected a finite number in [0, 3600]",
        ),
        (["--params", "0.5,0.3,0.8", "--duration", "-5"], "--duration=-5.0: expected"),
        (
            ["--params", "0.5,0.3,0.8", "--push", "0.1", "--push-at", "50"],
            "--push-at=50.0: the push would come at or after the trial's end (--duration=20.0)",
        ),
        (["--params", "0.5,0.3,0.8", "--push-at", "2"], "--push-at 2: needs --push"),
        (["--params", "0.5,0.3,0.8", "--whole", "--settle", "5"], "--settle 5 with --whole"),
        (["--params", "0.5,0.3,0.8", "--render", "x.json"], "--render x.json: expected a file"),
        (["--params", "0.5,0.3,0.8", "--animate", "x.png"], "ending in .gif"),
        (["--params", "0.5,0.3,0.8", "--stride-plot", "no/x.png"], "--stride-plot no/x.png"),
        (["--params", "0.5,0.3,0.8", "--dt", "1e-9"], "dt=1e-09: expected a finite number in"),
    ],
)
def test_cli_bad_input_exits_2_with_a_clear_message(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("python -m robots: error:") and message in err
    assert len(err.strip().splitlines()) == 1


def test_cli_unparsable_params_exit_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--params", "a,b,c"])
    assert exit_info.value.code == 2
    assert "comma-separated" in capsys.readouterr().err


def test_cli_render_writes_the_filmstrip(tmp_path, capsys):
    path = tmp_path / "film.png"
    assert main(["--params", "0.5,0.3,0.8", "--duration", "0.3", "--render", str(path)]) == 0
    assert path.exists() and path.stat().st_size > 1000


@pytest.mark.parametrize(
    "robot,params,target,lane",
    [("nao", "0.5,0.3,0.8", 1.5, 0.5), ("compliant", "0.5,0.5,0.5,0.5", 3.0, 1.0)],
)
def test_cli_target_and_lane_default_per_robot(monkeypatch, capsys, robot, params, target, lane):
    import robots.trial

    seen = []

    def fake_run_trial(spec):
        seen.append(spec)
        return fake_result(robot=spec.robot, params=spec.params, space=spec.space)

    monkeypatch.setattr(robots.trial, "run_trial", fake_run_trial)
    space = "report" if robot == "compliant" else "paper"
    assert main(["--robot", robot, "--space", space, "--params", params, "--settle", "2"]) == 0
    assert (seen[0].target_m, seen[0].lane_m, seen[0].settle_s) == (target, lane, 2.0)
    assert main(["--robot", robot, "--params", params]) == 0  # the robot's own space by default
    assert seen[1].space == space


def test_trial_errors_name_the_flags_once():
    from robots.__main__ import _as_flags

    assert _as_flags("dt=1e-09; --dt 3; duration_s=-5.0") == "--dt=1e-09; --dt 3; --duration=-5.0"
    assert _as_flags("friction_scales (0.8,)") == "friction_scales (0.8,)"  # not a field
