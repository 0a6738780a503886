"""The printed tables of ``python -m studies.bench``: each figure beside its target."""

from __future__ import annotations

from studies.bench.targets import Verdict
from studies.lib.common import format_table

SPEED_HEADERS = ("figure", "robot", "value", "target", "verdict")


def _fmt(value, spec: str = ".4g") -> str:
    return "-" if value is None else format(value, spec)


def _verdict_cells(verdicts: dict, target: str, scope: str) -> tuple[str, str]:
    v = verdicts.get((target, scope))
    return ("", "") if v is None else (v.threshold, v.label)


def _with_spread(value, spread, spec: str) -> str:
    """``median (min-max)`` of a repeated figure."""
    return f"{_fmt(value, spec)} ({_fmt(spread[0], spec)}-{_fmt(spread[1], spec)})"


def speed_table(report: dict, verdicts: dict) -> str:
    rows = []
    for robot, d in report["speed_details"].items():
        hold = ", ".join(f"{k} {v:.0f}" for k, v in d["physics_hold"].items())
        cpg_share = d["cpg_us_per_step"] * d["physics_steps_per_s"] / 1e4  # % of a bare step
        rows += [
            (
                "bare stepping steps/s (hold: " + hold + ")",
                robot,
                _fmt(d["physics_steps_per_s"], ".0f"),
                "",
                "",
            ),
            ("full trial steps/s (loop)", robot, _fmt(d["trial_steps_per_s"], ".0f"), "", ""),
            (
                "full trial / bare stepping, median (spread)",
                robot,
                _with_spread(d["trial_vs_physics"], d["trial_vs_physics_spread"], ".1%"),
                *_verdict_cells(verdicts, "trial_vs_physics", robot),
            ),
            (
                f"full trial steps/s end to end (set-up {d['trial_setup_s']:.3f} s/trial, "
                f"{d['trial_steps_per_trial']:.0f} steps/trial)",
                robot,
                _fmt(d["trial_end_to_end_steps_per_s"], ".0f"),
                "",
                "",
            ),
            (
                "trial overhead us/step beyond a bare step",
                robot,
                _fmt(d["trial_overhead_us_per_step"], ".0f"),
                "",
                "",
            ),
            (
                "  of which CPG us/step (% of a bare step)",
                robot,
                f"{d['cpg_us_per_step']:.1f} ({cpg_share:.0f} %)",
                "",
                "",
            ),
            (
                "  of which robot reflexes us/step",
                robot,
                _fmt(d["reflexes_us_per_step"], ".1f"),
                "",
                "",
            ),
            (
                f"real-time factor per core (dt {d['dt']:.4g} s)",
                robot,
                _fmt(d["real_time_factor_per_core"], ".1f"),
                "",
                "",
            ),
            (
                f"parallel efficiency, {d['parallel']['cores']} cores "
                f"(speed-up {d['parallel']['speedup']:.2f}x), median (spread)",
                robot,
                _with_spread(d["parallel_efficiency"], d["parallel"]["efficiency_spread"], ".1%"),
                *_verdict_cells(verdicts, "parallel_efficiency", robot),
            ),
        ]
    scope = "125 neurons, dim 3"
    ref = report["scaling"]["decision_reference"]
    rows += [
        (
            f"decision candidates/s ({ref['candidates']} vs 2 maps, eq. (3)), median (spread)",
            scope,
            _with_spread(
                report["decision_candidates_per_s"], ref["candidates_per_s_spread"], ".3g"
            ),
            *_verdict_cells(verdicts, "decision_candidates_per_s", scope),
        ),
        (
            "  with candidate sampling",
            scope,
            _fmt(ref["candidates_per_s_with_sampling"], ".3g"),
            "",
            "",
        ),
        ("SOM update us (eq. (4))", scope, _fmt(report["som_update_us"], ".1f"), "", ""),
    ]
    return format_table(SPEED_HEADERS, rows)


def scaling_tables(scaling: dict) -> str:
    decision = [
        (
            r["neurons"],
            r["dim"],
            r["candidates"],
            f"{r['candidates_per_s']:.3g}",
            f"{r['ns_per_candidate']:.0f}",
        )
        for r in scaling["decision_by_map_size"] + scaling["decision_by_dim"]
    ]
    som = [(r["neurons"], r["dim"], f"{r['us_per_update']:.1f}") for r in scaling["som_update"]]
    chains = [
        (f"chain of {r['joints']} links", r["joints"], f"{r['dt']:.4g}", f"{r['steps_per_s']:.0f}")
        for r in scaling["chain_steps_per_s"]
    ]
    chains += [
        (f"{r['robot']} (bare, contacts)", r["joints"], f"{r['dt']:.4g}", f"{r['steps_per_s']:.0f}")
        for r in scaling["robots"]
    ]
    return "\n\n".join(
        [
            "Decision cost against map size and dimension",
            format_table(
                ("neurons", "dim", "candidates", "candidates/s", "ns/candidate"), decision
            ),
            "SOM update cost against map size",
            format_table(("neurons", "dim", "us/update"), som),
            "Steps/s against actuated joints (fixed-base revolute chain, velocity motors, no contacts)",
            format_table(("model", "joints", "dt", "steps/s"), chains),
        ]
    )


def learning_table(learning: dict, budget: int | None) -> str:
    rows = []
    for opt, by_dim in learning.items():
        for dim, s in by_dim.items():
            first = s["first_success_median"]
            rows.append(
                (
                    opt,
                    dim,
                    f">{budget}" if first is None else f"{first:.1f}",
                    f"{s['failure_share']:.3f}",
                    f"{s['best_quality_median']:.3f}",
                    f"{s['recommendation_quality_median']:.3f}",
                    f"{s['success_rate']:.2f}",
                    s["runs"],
                    f"{s['wall_s_per_run_median']:.2f}",
                )
            )
    return format_table(
        (
            "optimizer",
            "dim",
            "first success (median)",
            "failure share",
            "best quality (median)",
            "recommendation quality (median)",
            "runs with a success",
            "runs",
            "s/run (median)",
        ),
        rows,
    )


def regions_table(by_landscape: dict) -> str:
    """Runs whose best success is on the best island, per optimizer and dim ("islands")."""
    rows = [
        (opt, dim, f"{s['best_region_runs']} / {s['runs']}", f"{s['failure_share']:.3f}")
        for opt, by_dim in by_landscape.get("islands", {}).items()
        for dim, s in by_dim.items()
    ]
    return format_table(("optimizer", "dim", "best on the best island", "failure share"), rows)


LEARNING_TARGETS = ("failure_share", "first_success", "best_quality", "best_log10_gap")


def learning_targets_table(verdicts: list[Verdict]) -> str:
    rows = [
        (v.target, v.scope, _fmt(v.value, ".3g"), v.threshold, v.label)
        for v in verdicts
        if v.target.startswith(LEARNING_TARGETS)
    ]
    return format_table(("target", "scope", "value", "threshold", "verdict"), rows)


def render(report: dict, verdicts: list[Verdict]) -> str:
    meta = report["meta"]
    by_key = {(v.target, v.scope): v for v in verdicts}
    walls = "".join(
        f", {suite} {meta[f'{suite}_wall_s']:.0f} s"
        for suite in ("speed", "learning")
        if f"{suite}_wall_s" in meta
    )
    parts = [
        f"Load average (1, 5, 15 min) before {_load(meta['loadavg_before'])}, after "
        f"{_load(meta['loadavg_after'])} on {meta['cores']} cores; wall {meta['wall_s']:.0f} s"
        + walls
        + (" (quick)" if meta["quick"] else "")
    ]
    if "speed_details" in report:
        parts += ["Speed", speed_table(report, by_key), scaling_tables(report["scaling"])]
    if "learning" in report:
        budget = meta["learning_config"]["budget"]
        landscapes = ", ".join(meta["learning_config"]["landscapes"])
        parts += [
            f"Learning efficiency (landscapes {landscapes}; budget {budget}; "
            f"plot {report['learning_plot']})",
            learning_table(report["learning"], budget),
        ]
        if "islands" in report.get("learning_by_landscape", {}):
            parts += ["Several regions (islands)", regions_table(report["learning_by_landscape"])]
        parts += [
            "Learning targets",
            learning_targets_table(verdicts),
        ]
    return "\n\n".join(parts)


def _load(values) -> str:
    return ", ".join(f"{v:.2f}" for v in values)
