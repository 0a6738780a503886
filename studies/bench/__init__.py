"""python -m studies.bench — speed and learning-efficiency benchmarks side by side (issue 9).

    python -m studies.bench --suite speed|learning|all [--quick] [--json PATH] [--seeds N]
                            [--budget N] [--robots nao,compliant]

``--suite speed``: per robot, bare PyBullet stepping, the full trial and their ratio, the CPG
cost per step, the real-time factor per core, the runner's parallel efficiency on all cores; the
QARL decision throughput against 125-neuron maps, the SOM update cost, and how costs grow (steps/s
against joints, decision cost against map size and dimension). See ``studies.bench.speed`` and
``studies.bench.scaling`` for what each figure measures.

``--suite learning``: hybrid, qarl, cmaes, random and the installed peers (optuna_tpe,
optuna_cmaes, nevergrad; ``--optimizers`` picks others) on the toy landscapes (``hybrid.landscapes``)
at a fixed budget: trials to first success, failure share, best and recommended quality; a table
and a plot. See ``studies.bench.learning``.

Each figure is printed beside its target with PASS / MISS; ``--json`` writes one object whose keys
include physics_steps_per_s, trial_steps_per_s, trial_vs_physics, cpg_us_per_step,
parallel_efficiency (per robot), decision_candidates_per_s and learning ({optimizer: {dim:
{first_success_median, failure_share, best_quality_median, recommendation_quality_median}}}).
Timings depend on the machine's load: the load average before and after is recorded.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import sys
from datetime import datetime
from pathlib import Path

from hybrid.errors import UsageError, add_debug_option, cli_main, comma_separated
from studies.bench import tables as bench_tables
from studies.bench.config import SUITES, LearningConfig, SpeedConfig
from studies.bench.targets import all_verdicts, coco_verdicts
from studies.lib import common

PER_ROBOT_KEYS = (
    "physics_steps_per_s",
    "trial_steps_per_s",
    "trial_vs_physics",
    "cpg_us_per_step",
    "real_time_factor_per_core",
    "parallel_efficiency",
)


def _name_list(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"expected comma-separated names, got {text!r}")
    return names


def _instances(text: str) -> tuple[int, ...]:
    """COCO instance ids: "2-6" (a range A-B with A <= B) or "2,3,4"."""
    try:
        if "-" in text:
            low, high = (int(v) for v in text.split("-"))
            if low > high:
                raise ValueError(text)
            return tuple(range(low, high + 1))
        return tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected instances like 2-6 (a range A-B with A <= B) or 2,3,4, got {text!r}"
        ) from None


_int_list = comma_separated(int, "comma-separated integers")

# The options that change a suite's preset (``SpeedConfig``, ``LearningConfig``, ``CocoConfig``,
# full or --quick); without them the preset's value stands. (flag, type, help) rows.
PRESET_OPTIONS = (
    (
        "--seeds",
        common.positive_int,
        "learning: seeds per optimizer, landscape and dim (default 10; quick 2)",
    ),
    ("--budget", common.positive_int, "learning: trials per run (default 300; quick 48)"),
    (
        "--optimizers",
        _name_list,
        "learning: comma-separated optimizers (default the built-ins hybrid, "
        "qarl, cmaes, random and the installed peers)",
    ),
    ("--robots", _name_list, "speed: comma-separated robots (default nao,compliant)"),
    (
        "--landscapes",
        _name_list,
        "learning: comma-separated landscapes (default ball,band,ellipsoid,islands; also "
        "edge, whose best success lies on the region's boundary, shell, a thin curved "
        "region, and coins, a ball whose points walk by a fixed coin each; quick band)",
    ),
    ("--dims", _int_list, "learning: comma-separated dimensions (default 2,3,5,10; quick 2,3)"),
)
COCO_PRESET_OPTIONS = (
    ("--instances", _instances, "coco: COCO instance ids, e.g. 2-6 (default 2-6; quick 2)"),
    (
        "--problems-per-dim",
        common.positive_int,
        "coco: narrow problems per dimension (default 15; quick 2)",
    ),
)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m studies.bench",
        description=__doc__.split("\n\n")[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--suite", choices=SUITES, default="all", help="which benchmarks to run")
    p.add_argument("--quick", action="store_true", help="a smoke run for CI (under a minute)")
    p.add_argument("--json", type=Path, default=None, metavar="PATH", help="write the report here")
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="PNG",
        help="learning plot (default: beside --json, else runs/<time>-bench/)",
    )
    common.add_options(p, PRESET_OPTIONS)
    p.add_argument(
        "--n-jobs",
        type=common.n_jobs_arg,
        default=-1,
        help="learning: processes sharing the runs (-1 = all cores; results do not "
        "depend on it). The speed suite always measures 1 and all cores",
    )
    common.add_options(p, COCO_PRESET_OPTIONS)
    p.add_argument("--seed", type=common.non_negative_int, default=0, help="base seed")
    add_debug_option(p)
    return p


def _changes(**values) -> dict:
    return {k: v for k, v in values.items() if v is not None}


def _run_changes(args, **more) -> dict:
    """The changes the command line makes to the learning and the COCO presets' runs (seeds,
    budget, dims, base seed, processes), and ``more``."""
    return _changes(
        seeds=args.seeds,
        budget=args.budget,
        dims=args.dims,
        seed=args.seed,
        n_jobs=args.n_jobs,
        **more,
    )


def coco_config(args):
    """The COCO suite's configuration from the command line, or None when not asked for."""
    if args.suite != "coco":
        return None
    from studies.bench.coco import CocoConfig, default_coco_optimizers

    preset = CocoConfig.quick if args.quick else CocoConfig.full
    return preset(
        **_run_changes(
            args,
            optimizers=args.optimizers or default_coco_optimizers(),
            instances=args.instances,
            problems_per_dim=args.problems_per_dim,
        )
    )


def coco_report(config, plot_path: Path) -> dict:
    from studies.bench.coco import coco_benchmarks, plot_coco, render_coco

    common.say(
        f"coco: {len(config.optimizers)} optimizers x dims {list(config.dims)} x "
        f"{config.problems_per_dim} narrow problems x {config.seeds} seeds ..."
    )
    report = coco_benchmarks(config)
    report["coco_plot"] = str(plot_coco(report["coco"], plot_path))
    common.say(render_coco(report["coco"]))
    return report


def make_configs(args) -> tuple[SpeedConfig | None, LearningConfig | None]:
    """The suites' configurations from the command line; ValueError names a bad value."""
    speed = learning = None
    if args.suite in ("speed", "all"):
        preset = SpeedConfig.quick if args.quick else SpeedConfig.full
        speed = preset(**_changes(robots=args.robots, seed=args.seed))
    if args.suite in ("learning", "all"):
        preset = LearningConfig.quick if args.quick else LearningConfig.full
        learning = preset(
            **_run_changes(args, optimizers=args.optimizers, landscapes=args.landscapes)
        )
    return speed, learning


def speed_report(config: SpeedConfig) -> dict:
    from robots.registry import make_robot
    from studies.bench.scaling import scaling_benchmarks
    from studies.bench.speed import robot_benchmarks

    details = {}
    for robot in config.robots:
        common.say(f"speed: {robot} ...")
        details[robot] = robot_benchmarks(robot, config)
    common.say("speed: decision throughput, SOM update, revolute chains ...")
    scaling = scaling_benchmarks(config, chain_dt=make_robot(config.robots[0]).dt)
    scaling["robots"] = [
        {
            "robot": r,
            "joints": len(make_robot(r).joints),
            "dt": d["dt"],
            "steps_per_s": d["physics_steps_per_s"],
        }
        for r, d in details.items()
    ]
    report = {key: {r: d[key] for r, d in details.items()} for key in PER_ROBOT_KEYS}
    report["decision_candidates_per_s"] = scaling["decision_reference"]["candidates_per_s"]
    report["spread"] = {
        "trial_vs_physics": {r: d["trial_vs_physics_spread"] for r, d in details.items()},
        "parallel_efficiency": {r: d["parallel"]["efficiency_spread"] for r, d in details.items()},
        "decision_candidates_per_s": scaling["decision_reference"]["candidates_per_s_spread"],
    }
    report["som_update_us"] = scaling["som_update_us_125"]
    report["speed_details"] = details
    report["scaling"] = scaling
    return report


def learning_report(config: LearningConfig, plot_path: Path) -> dict:
    from studies.bench.learning import learning_benchmarks, plot_learning

    common.say(
        f"learning: {len(config.optimizers)} optimizers x {len(config.landscapes)} "
        f"landscapes x {len(config.dims)} dims x {config.seeds} seeds ..."
    )
    report = learning_benchmarks(config)
    report["learning_plot"] = str(plot_learning(report["learning"], config, plot_path))
    return report


def _plot_path(args) -> Path:
    if args.plot is not None:
        return args.plot
    if args.json is not None:
        return args.json.with_name(args.json.stem + "_learning.png")
    return Path("runs") / f"{datetime.now():%Y%m%d-%H%M%S}-bench" / "learning.png"


def _meta(args, speed, learning) -> dict:
    import dataclasses

    return {
        "started": datetime.now().isoformat(timespec="seconds"),
        "suite": args.suite,
        "quick": bool(args.quick),
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "packages": common.environment()["packages"],
        "loadavg_before": list(os.getloadavg()),
        "speed_config": None if speed is None else dataclasses.asdict(speed),
        "learning_config": None if learning is None else dataclasses.asdict(learning),
    }


def main(argv: list[str] | None = None) -> int:
    return cli_main(_main, argv, "python -m studies.bench")


def _check_writable(path: Path | None, option: str) -> None:
    """Refuse an output file whose folder cannot be made, before the benchmarks run."""
    if path is None:
        return
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise UsageError(f"{option} {path}: cannot write into {folder}; choose another path")
    if path.is_dir():
        raise UsageError(f"{option} {path} is a folder; give a file name")
    suffix = ".json" if option == "--json" else ".png"
    if path.suffix.lower() != suffix:
        raise UsageError(f"{option} {path}: expected a file name ending in {suffix}")
    if option == "--json" and path.exists() and not _is_report(path):
        raise UsageError(f"{option} {path} exists and is not a bench report; choose another path")


def _is_report(path: Path) -> bool:
    """An earlier bench report (a JSON object with its "meta"), which a new one may replace."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(data, dict) and "meta" in data


def _main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        speed, learning = make_configs(args)
    except ValueError as exc:
        parser.error(str(exc))
    _check_writable(args.json, "--json")
    _check_writable(args.plot, "--plot")
    if args.suite == "coco":
        return _coco_main(args, parser)
    watch = common.Stopwatch()
    report = {"meta": _meta(args, speed, learning)}
    if speed is not None:
        report.update(speed_report(speed))
        report["meta"]["speed_wall_s"] = watch.elapsed
    if learning is not None:
        started = watch.elapsed
        report.update(learning_report(learning, _plot_path(args)))
        report["meta"]["learning_wall_s"] = watch.elapsed - started
    report["meta"]["loadavg_after"] = list(os.getloadavg())
    report["meta"]["wall_s"] = watch.elapsed
    verdicts = all_verdicts(report)
    report["targets"] = [v.to_dict() for v in verdicts]
    common.say(bench_tables.render(report, verdicts))
    if args.json is not None:
        common.write_json(args.json, report)
        common.say(f"wrote {args.json}")
    return 0


def _coco_main(args, parser) -> int:
    from studies.bench.coco import BASELINE, coco_available

    if not coco_available():
        common.say(
            'coco: skipped -- COCO is not installed (pip install "hybrid-qarl[coco]", '
            "which brings the coco-experiment package, import name cocoex)"
        )
        return 0
    try:
        config = coco_config(args)
    except ValueError as exc:
        parser.error(str(exc))
    watch = common.Stopwatch()
    report = {
        "meta": {
            "started": datetime.now().isoformat(timespec="seconds"),
            "suite": "coco",
            "quick": bool(args.quick),
            "cores": os.cpu_count(),
            "loadavg_before": list(os.getloadavg()),
            "coco_config": dataclasses.asdict(config),
        }
    }
    plot = args.plot or (
        args.json.with_name(args.json.stem + "_coco.png")
        if args.json
        else Path("runs") / f"{datetime.now():%Y%m%d-%H%M%S}-bench" / "coco.png"
    )
    report.update(coco_report(config, plot))
    report["meta"].update(wall_s=watch.elapsed, loadavg_after=list(os.getloadavg()))
    verdicts = coco_verdicts(report["coco"], BASELINE)
    report["targets"] = [v.to_dict() for v in verdicts]
    if verdicts:
        common.say("COCO targets\n\n" + bench_tables.learning_targets_table(verdicts))
    common.say(f"coco: {watch.elapsed:.0f} s; plot {plot}")
    if args.json is not None:
        common.write_json(args.json, report)
        common.say(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
