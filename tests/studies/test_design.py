import json

import numpy as np
import pytest

from robots.compliant import CompliantHumanoid
from studies import design


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "run"
    code = design.main(["--quick", "--out", str(out), "--n-jobs", "1", "--no-progress"])
    return code, out


def test_the_box_centre_is_the_robots_current_design():
    centre = design.constants_of(np.full(len(design.DESIGN), 0.5), span=0.25)
    assert centre == design.current_constants()
    assert len(design.DESIGN) == 21
    robot = design.robot_of(centre)
    default = CompliantHumanoid()
    assert robot.cpg_config() == default.cpg_config()
    assert (robot.reflex, robot.impedance, robot.gait) == (
        default.reflex,
        default.impedance,
        default.gait,
    )


def test_the_box_edges_move_each_constant_by_the_span():
    low = design.constants_of(np.zeros(len(design.DESIGN)), span=0.2)
    now = design.current_constants()
    assert low["impedance"]["kp"] == pytest.approx(0.8 * now["impedance"]["kp"])
    # a negative constant moves by its magnitude too
    gain = now["gait"]["sway_entrainment_gain"]
    assert low["gait"]["sway_entrainment_gain"] == pytest.approx(gain - 0.2 * abs(gain))


@pytest.mark.parametrize("unit", [np.full(3, 0.5), np.full(20, 1.5), np.full(20, np.nan)])
def test_a_bad_design_vector_is_refused(unit):
    with pytest.raises(ValueError, match="a design is 21 numbers in"):
        design.constants_of(unit, span=0.25)


def test_a_bad_span_is_refused_in_one_line(tmp_path, capsys):
    assert design.main(["--quick", "--span", "1.5", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "span must be a number in (0, 1), got 1.5" in err[0]


def test_quick_run_writes_the_constants_it_found_and_how(quick_out):
    found = json.loads((quick_out / "design.json").read_text())
    assert found["command"].startswith("python -m studies.design --quick")
    assert found["seed"] == 0 and "perturbation set" in found["objective"]
    assert found["current"]["constants"] == design.current_constants()
    names = {name for _, name in design.DESIGN}
    best = found["best"]["constants"]
    assert {n for group in best.values() for n in group} == names
    lines = [json.loads(line) for line in (quick_out / "trials.jsonl").read_text().splitlines()]
    assert len(lines) == found["trials"] == 2
    assert set(lines[found["best_trial"]]["physical"]) == names
    # every simulation is counted: 2 per design (stand, walk) here, plus the two re-scores
    assert found["simulations"] == 2 * 2 + 2 * 2


def test_the_robots_constants_name_the_design_run_that_validated_them():
    from robots.compliant.gait import DESIGN_PROVENANCE

    run = DESIGN_PROVENANCE["validated_by"]
    assert run["command"].startswith("python -m studies.design")
    assert isinstance(run["seed"], int) and isinstance(run["adopted"], bool)
    args = design.build_parser().parse_args(run["command"].split()[3:])
    assert args.budget >= 1 and args.span == 0.25
