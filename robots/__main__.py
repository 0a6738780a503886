"""python -m robots --robot nao --params 0.5,0.3,0.8 [--terrain flat] ... : one trial as JSON."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
from pathlib import Path

from hybrid.errors import UsageError, add_debug_option, cli_main, comma_separated
from robots.registry import ROBOTS, task_defaults
from robots.spec import SPACES, Perturbations, TrialSpec
from robots.terrain import TERRAINS

_params = comma_separated(float, "comma-separated numbers in [0, 1]")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m robots", description="Run one robot trial, print JSON."
    )
    p.add_argument("--robot", default="nao", help=f"one of {sorted(ROBOTS)}")
    p.add_argument(
        "--params", type=_params, required=True, help="normalised CPG parameters, e.g. 0.5,0.3,0.8"
    )
    p.add_argument(
        "--space",
        default=None,
        help=f"one of {list(SPACES)} (default: the robot's own: paper for nao, report for "
        "compliant)",
    )
    p.add_argument(
        "--terrain",
        default="flat",
        help=f"one of {sorted(TERRAINS)} or a pattern like up7.5, down3, flat_to_up8",
    )
    p.add_argument("--duration", type=float, default=20.0, help="trial duration (s)")
    p.add_argument(
        "--target",
        type=float,
        default=None,
        help="target distance (m; default 1.5 for nao as the paper, 3 for compliant as "
        "the Atlas study)",
    )
    p.add_argument(
        "--lane",
        type=float,
        default=None,
        help="lane half-width (m; default 0.5 for nao, 1 for compliant)",
    )
    p.add_argument(
        "--settle",
        type=float,
        default=1.0,
        help="a success must still be up this long after the target, or until --duration if "
        "that comes first (s; the Atlas study uses the whole trial: --settle 20)",
    )
    p.add_argument(
        "--whole",
        action="store_true",
        help="walk the whole --duration: no stop at the target, and a success must "
        "stay up to the end (settle = duration); the stride report (n_strides, "
        "stride_time_cv, stride_length_cv, stride_alternation, steady) then judges the long walk",
    )
    p.add_argument(
        "--push",
        type=float,
        default=0.0,
        metavar="MPS",
        help="lateral push on the torso at --push-at s: a +y velocity change of the "
        "whole robot in m/s, applied over 0.1 s (0 = none); the trial runs on past the "
        "target until 5 s after the push and succeeds only if up until then",
    )
    p.add_argument("--push-at", type=float, default=5.0, metavar="S", help="time of --push (s)")
    p.add_argument(
        "--torso-mass-scale",
        type=float,
        default=1.0,
        metavar="K",
        help="the torso's mass and inertia times K (a payload: K > 1; default 1)",
    )
    p.add_argument(
        "--stride-plot",
        default=None,
        metavar="PNG",
        help="write the stride times and lengths against time (matplotlib)",
    )
    p.add_argument(
        "--gait",
        default=None,
        help="the NAO's robot-side gait table: default (the paper box's gait), stepping "
        '(the weight-shift reflex, docs/measurements.md "NAO, 120 s") or balanced (the balance '
        'reflexes: foot placement, docs/measurements.md "NAO, balanced gait"); default: default',
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--friction", type=float, default=None, help="ground friction (default: terrain's)"
    )
    p.add_argument("--dt", type=float, default=None, help="physics step (default: the robot's)")
    p.add_argument("--robust", action="store_true", help="re-run under the default Perturbations")
    p.add_argument("--record", action="store_true", help="include the per-step torso trace")
    p.add_argument("--render", default=None, metavar="PNG", help="write a filmstrip (TinyRenderer)")
    p.add_argument(
        "--animate",
        default=None,
        metavar="GIF",
        help="write an animated GIF of the walk, the camera following the robot",
    )
    add_debug_option(p)
    return p


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


PICTURES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")  # what matplotlib writes for a figure


def main(argv: list[str] | None = None) -> int:
    return cli_main(_main, argv, "python -m robots")


def _check_render_path(
    path: str | None, option: str = "--render", allowed: tuple[str, ...] = PICTURES
) -> None:
    """A picture is written after the trial: refuse a path it cannot be written to first."""
    if path is None:
        return
    target = Path(path)
    if target.is_dir():
        raise UsageError(f"{option} {path} is a folder; give a file name")
    if target.suffix.lower() not in allowed:
        raise UsageError(f"{option} {path}: expected a file name ending in {' / '.join(allowed)}")
    folder = target.parent
    if not folder.is_dir():
        raise UsageError(f"{option} {path}: no folder {folder}; create it or choose another path")
    if not os.access(folder, os.W_OK):
        raise UsageError(f"{option} {path}: cannot write into {folder}; choose another path")


def _check_flags(args, parser) -> None:
    """Refuse a flag the trial would ignore."""
    if args.push_at != parser.get_default("push_at") and not args.push:
        raise UsageError(f"--push-at {args.push_at:g}: needs --push")
    if args.whole and args.settle != parser.get_default("settle"):
        raise UsageError(f"--settle {args.settle:g} with --whole: a whole walk settles to its end")


def _robot(args):
    """The robot model --gait asks for, or None (the registered robot as it is)."""
    if args.gait is None:
        return None
    if args.robot != "nao":
        raise UsageError(f"--gait applies to the NAO only, not to --robot {args.robot}")
    from robots.nao import NAO, NAOSettings

    try:
        return NAO(NAOSettings(gait=args.gait))
    except ValueError as exc:
        raise UsageError(str(exc)) from None


# TrialSpec's fields as the command line spells them, for its errors
_FLAGS = {
    "duration_s": "--duration",
    "target_m": "--target",
    "lane_m": "--lane",
    "settle_s": "--settle",
    "push_mps": "--push",
    "push_at_s": "--push-at",
    "torso_mass_scale": "--torso-mass-scale",
    "friction": "--friction",
    "dt": "--dt",
    "params": "--params",
}


def _as_flags(message: str) -> str:
    """A TrialSpec error with its field names as the flags that set them (``duration_s=-5.0``
    -> ``--duration=-5.0``)."""
    for field, flag in _FLAGS.items():
        message = re.sub(rf"(?<![-\w]){field}\b", flag, message)  # not inside a flag
    return message


def _spec(args, task) -> TrialSpec:
    target, lane = task.target_m, task.lane_m
    return TrialSpec(
        robot=args.robot,
        terrain=args.terrain,
        params=args.params,
        space=task.space if args.space is None else args.space,
        duration_s=args.duration,
        target_m=target if args.target is None else args.target,
        lane_m=lane if args.lane is None else args.lane,
        settle_s=args.duration if args.whole else args.settle,
        stop_at_target=not args.whole,
        push_mps=args.push,
        push_at_s=args.push_at,
        torso_mass_scale=args.torso_mass_scale,
        seed=args.seed,
        friction=args.friction,
        dt=args.dt,
        robust=Perturbations() if args.robust else None,
        record=args.record,
        render=args.render,
        animate=args.animate,
    )


def _main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _check_flags(args, parser)
    task = task_defaults(args.robot)
    try:
        spec = _spec(args, task)
    except ValueError as exc:
        raise UsageError(_as_flags(str(exc))) from None
    _check_render_path(args.render)
    _check_render_path(args.animate, "--animate", (".gif",))
    _check_render_path(args.stride_plot, "--stride-plot")
    from robots.trial import run_trial

    robot = _robot(args)
    res = run_trial(spec) if robot is None else run_trial(spec, robot)
    if args.stride_plot:
        from robots.strides import plot_strides

        plot_strides(res, args.stride_plot, title=f"{spec.robot} {spec.terrain} {spec.params}")
    result = res.to_dict()
    if not args.record:
        result.pop("trace", None)
    print(json.dumps(_json_safe(result)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
