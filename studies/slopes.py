"""python -m studies.slopes — the QARL paper's sloped terrain and switching study (§V-VI).

Success and failure maps learnt from scratch on a 10° uphill and a 10° downhill slope, with
adaptive and with fixed vigilance (s_vig = -0.15), QARL on (Figs. 11-12), and a flat-ground run
for the switching patterns. Then switching (Fig. 13): walking flat -> uphill and downhill -> flat,
an inertial detector (filtered torso pitch beyond a threshold for a hold time) switches gradually
from one terrain's success-map neuron to the other's; torso pitch with and without
switching, and falls counted over repeated runs (small initial joint noise, one seed each).

Documented choices: on a slope the ankle pitch posture is set so the soles are parallel to it
(§V: "only the ankle pitch joint is initialized from stance position"); a pattern is (neuron,
that posture) and switching blends both. The paper's neuron is the success-map neuron closest
to the best trial (§II-F); a terrain without any success falls back to its longest surviving
trial, said so in summary.json. Trials run in batches of --batch-size (paper: 1).

Switching departures (issue #8; the measurements are in ``calibrate_detectors``): with
--pattern reliable (the default) each terrain's pattern is, among the paper's neuron and the
neurons nearest to the best successes, the one that most often reaches the switching walks'
target on its own terrain in --pattern-checks noisy walks (--pattern best: the paper's neuron,
still checked). The detector direction is the measured one (``DIRECTIONS``: onto the uphill
the torso tips back, "below"; off the downhill it tips forward, "above"), and by default its
threshold is measured: the extreme of the filtered torso pitch towards that direction over the
first pattern's own-terrain check walks, plus --threshold-margin. --detector-direction outside
fires instead when the filtered signal leaves the band of those walks (their min and max, each
widened by --threshold-margin), either way. On --resume the switching
options come from the command line (and are recorded in study.json's ``arguments``, as the other
studies record what a resume may change): the learnt maps are reused, the pattern checks
(patterns.json) and the switching runs are redone only if their settings changed.
The filmstrips of Fig. 13 (b, d) are not drawn.

``--robust`` (``studies.lib.robustness``): a learning trial succeeds only if its nominal run and
the perturbation set succeed (on its terrain, with its ankle posture). The study ends by
re-running the downhill run's (``CHECKED``) best trial and recommendation under the whole set
(``robustness`` in summary.json); ``simulations`` counts the learning runs' simulations and
those of that check (the pattern checks and switching walks are counted in their sections).

Seeds and the detector's signal (issue #17): every learning run runs at each of --seeds (default
0-4), all side by side on the cores (``hybrid.runner.many``) while each learns after every trial
(--batch-size 1, the paper's loop); each table row is the median and the range over the seeds
(``studies.lib.paper_runs.AGREE_RULE``). --box-trials uniform draws of Omega
on the uphill, without screening, measure the uphill's success share (the cause of its N_s/N_f
row). The switching walks use the first seed's maps. --detector-signal ankle_correction (the
default, a departure) detects the terrain change on the inertial ankle controller's correction
(``robots.switching.ankle_correction``) instead of the torso pitch the controller holds level
(--detector-signal torso_pitch, the paper's cue); its directions are measured
(``SIGNAL_DIRECTIONS``).

--slope-lean SHARE (a departure, off by default): each slope's pattern also leans the torso into
the slope by SHARE of its angle (``robots.switching.slope_torso_lean``: the inertial ankle
controller's torso-pitch target, forward on the uphill, back on the downhill), in the learning
runs, the pattern checks and the switching walks, and switching blends the lean with the rest
of the pattern. Why (measured on the balanced gait, docs/measurements.md): with the gait's own
target its flat walker creeps up the 10° uphill (0.2-1.4 m in 30 s) and no learning run found an
uphill success; leant forward by 0.06 rad it reaches 1.5 m in 19-25 s in 4 of 4 walks.

--switch-when no-go (a departure, off by default): a detected terrain change switches only when
the new terrain's maps say no-go for the pattern walking (eq. (3) at the paper's fixed vigilance,
``switch_decisions``) or that terrain's run found no success, so a pattern the new terrain's
success map already covers keeps walking instead of being blended into another (its walks "with
switching" are then its walks without); the paper (and 'detected') switches on every detection.
"""

from __future__ import annotations

import copy
import functools
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hybrid.errors import UsageError
from hybrid.runner import added_field
from robots.spec import MAX_TARGET_M, TrialResult, TrialSpec
from robots.switching import (
    MAX_RAMP_S,
    SIGNALS,
    DetectorConfig,
    Pattern,
    SwitchingSpec,
    filtered_extreme,
    run_switching_trial,
    slope_ankle_offset,
    slope_torso_lean,
)
from robots.trial import run_robust
from studies.lib import common, figures, robustness
from studies.lib import paper_runs as pr
from studies.lib.learning import PlannedRun, execute_many, physical_of, success_maps
from studies.lib.trials import RobotTrial

DESCRIPTION = __doc__.split("\n\n")[0] + (
    " Writes one sub-folder per learning run, summary.json and PNG figures to --out."
)

SLOPES = {"flat": 0.0, "up10": 10.0, "down10": -10.0}
# run name: (terrain, adaptive vigilance)
RUNS = {
    "up10_adaptive": ("up10", True),
    "up10_fixed": ("up10", False),
    "down10_adaptive": ("down10", True),
    "down10_fixed": ("down10", False),
    "flat_adaptive": ("flat", True),
}
# transition terrain: (terrain walked first, terrain walked next)
TRANSITIONS = {"flat_to_up10": ("flat", "up10"), "down10_to_flat": ("down10", "flat")}
# Detector thresholds: by default measured (None), see calibrate_detectors; a number (deg of
# torso pitch, + forward) on the command line overrides it.
DEFAULT_THRESHOLDS_DEG = {"flat_to_up10": None, "down10_to_flat": None}
# Which way the transition moves the torso pitch (+ forward), measured without switching (seed-0
# maps, 10 noisy walks each): stepping onto the uphill tips it back (a filtered dip to -3 deg),
# walking off the downhill tips it forward (+5 -> +20 deg within 0.5 s, the fall).
DIRECTIONS = {"flat_to_up10": "below", "down10_to_flat": "above"}
# The ankle correction (+ dorsiflexion), measured without switching (a flat walker, issue #17):
# onto the uphill the controller dorsiflexes the ankles by about the slope to hold the torso (to
# its limit of 17 deg while the robot stalls); off the downhill it plantarflexes (to -17 deg).
SIGNAL_DIRECTIONS = {
    "torso_pitch": DIRECTIONS,
    "ankle_correction": {"flat_to_up10": "above", "down10_to_flat": "below"},
}
# when a detected terrain change switches patterns (--switch-when, the paper's first); "no-go"
# asks the new terrain's maps at the paper's fixed vigilance (switch_decisions)
SWITCH_WHEN = ("detected", "no-go")
BOX_TERRAIN = "up10"  # where --box-trials measure the success share of Omega
PATTERN_CHOICES = ("reliable", "best")
CHECKED = "down10_adaptive"  # the run whose best trial and recommendation are re-run
CHECK_SEED0 = 1000  # seeds of the own-terrain check walks (not the switching runs' 0..)
PAPER = {
    "ratio_fixed_up10": 0.1,
    "ratio_adaptive_up10": "rising towards 1",
    "map_size": "downhill map larger than uphill",
    "falls_without": "falls on flat -> up",
    "falls_with": 0,
}


@dataclass(frozen=True)
class PatternTrial(RobotTrial):
    """RobotTrial on a terrain with the ankle posture and torso lean of that terrain
    (robots.switching)."""

    ankle_offset_rad: float = 0.0
    torso_lean_rad: float = added_field(0.0)  # --slope-lean; older folders resume without it

    def result(self, x, seed: int, **changes) -> TrialResult:
        params = tuple(float(v) for v in np.asarray(x, dtype=float))
        spec = replace(self.spec, params=params, seed=int(seed), **changes)
        return run_robust(spec, self._single)  # with spec.robust: the perturbation set too

    def _single(self, spec: TrialSpec) -> TrialResult:
        pattern = Pattern(spec.params, self.ankle_offset_rad, self.torso_lean_rad)
        switching = SwitchingSpec(replace(spec, robust=None), pattern, gait=self.gait_table())
        return run_switching_trial(switching).result

    def gait_table(self) -> str | None:
        return None  # the registered NAO


@dataclass(frozen=True)
class GaitPatternTrial(PatternTrial):
    """A PatternTrial of the NAO with another gait table (--gait); a separate class so that a
    default-gait study's identity is the one its folder stored."""

    gait: str = "balanced"

    def gait_table(self) -> str | None:
        return self.gait


# The detector's and the switching walks' number options: (flag, type, default, help) rows.
DETECTOR_OPTIONS = (
    (
        "--threshold-margin",
        common.finite_float,
        0.5,
        "measured thresholds: deg beyond the own-terrain extreme",
    ),
    ("--hold", common.finite_float, 0.1, "detector hold time (s)"),
    (
        "--filter",
        common.finite_float,
        0.3,
        "detector low-pass time constant (s); 0.3 s averages out the "
        "step's sway (measured: at 0.1 s the flat walk's own dips reach "
        "the uphill's, see calibrate_detectors)",
    ),
    (
        "--arm-after",
        common.finite_float,
        1.5,
        "detector ignores the first ARM_AFTER s (start-up transient)",
    ),
)
PATTERN_AND_WALK_OPTIONS = (
    ("--pattern-candidates", common.positive_int, 8, "'reliable': neurons tried per terrain"),
    (
        "--pattern-checks",
        common.positive_int,
        5,
        "own-terrain walks per pattern (also measure the thresholds)",
    ),
    ("--ramp", common.finite_float, 1.0, "time over which the pattern blends from A to B (s)"),
    (
        "--switch-target",
        common.finite_float,
        2.0,
        "distance (m) of the switching walks: 0.5 m before the transition, the rest after it",
    ),
    ("--switch-duration", common.finite_float, 40.0, "length of the switching walks (s)"),
)


def add_detector_options(parser) -> None:
    """The terrain detector's threshold per transition, then ``DETECTOR_OPTIONS``."""
    for transition, default in DEFAULT_THRESHOLDS_DEG.items():
        parser.add_argument(
            f"--threshold-{transition.replace('_', '-')}",
            type=common.finite_float,
            default=default,
            dest=f"threshold_{transition}",
            help=f"detector threshold on {transition} (deg of the detector's "
            "signal); default: measured on the first terrain (the "
            "extreme of its own-terrain walks beyond --threshold-margin). "
            "Fires in the measured direction (SIGNAL_DIRECTIONS)",
        )
    common.add_options(parser, DETECTOR_OPTIONS)


def build_parser():
    parser = common.study_parser(
        "python -m studies.slopes", DESCRIPTION, budget=300, resume_may_change=SWITCHING_OPTIONS
    )
    pr.add_paper_trial_options(parser, box_terrain=BOX_TERRAIN)
    parser.add_argument(
        "--repeats",
        type=common.positive_int,
        default=20,
        help="switching runs per transition and condition (falls are counted)",
    )
    parser.add_argument(
        "--detector-signal",
        choices=SIGNALS,
        default="ankle_correction",
        help="what the terrain detector reads: the inertial ankle controller's "
        "correction (default, a departure: it moves by about the slope and "
        "stays) or the torso pitch (the paper's cue, which that controller "
        "holds level)",
    )
    parser.add_argument(
        "--init-noise",
        type=common.finite_float,
        default=0.01,
        help="initial joint noise (rad) of the repeated switching runs",
    )
    parser.add_argument(
        "--detector-direction",
        choices=("measured", "outside"),
        default="measured",
        help="which way the detector fires: 'measured' (default) = past one threshold in the "
        "direction measured on the default gait (SIGNAL_DIRECTIONS); 'outside' = outside the "
        "band of the first pattern's own-terrain check walks (their filtered signal's min and "
        "max, widened by --threshold-margin), whichever way the new terrain moves the signal",
    )
    add_detector_options(parser)
    parser.add_argument(
        "--pattern",
        choices=PATTERN_CHOICES,
        default="reliable",
        help="switching patterns: 'best' = the paper's best success-map neuron "
        "(§II-F); 'reliable' (default, a departure) = among the best neuron "
        "and the neurons of the best successes, the one that most often "
        "reaches --switch-target on its own terrain in --pattern-checks "
        "noisy walks (ties: the paper's order)",
    )
    common.add_options(parser, PATTERN_AND_WALK_OPTIONS)
    robustness.add_option(parser)
    pr.add_gait_option(parser)
    parser.add_argument(
        "--switch-when",
        choices=SWITCH_WHEN,
        default=SWITCH_WHEN[0],
        help="'detected' (default, the paper): every detected terrain change switches to the "
        "new terrain's pattern; 'no-go' (a departure): only when eq. (3) on the new terrain's "
        "maps, at the paper's fixed vigilance, says no-go for the pattern walking, or when the "
        "new terrain's run found no success (switch_decisions)",
    )
    parser.add_argument(
        "--slope-lean",
        type=common.finite_float,
        default=0.0,
        help="torso lean into a slope, as a share in [0, 1] of its angle (a departure, "
        "robots.switching.slope_torso_lean): the ankle controller's torso-pitch target rises "
        "by share x the slope on the uphill and falls by it on the downhill, in the slope's "
        "learning runs, pattern checks and switching walks; default 0 (the gait's own target "
        "on every terrain)",
    )
    return parser


def settings(args) -> dict:
    """The learning runs' identity (a resume must match it)."""
    quick = common.quick_values(
        args, args.quick, budget=4, duration=3.0, seeds=lambda seeds: seeds[:2], box_trials=2
    )
    budget, duration, seeds, box = (quick[k] for k in ("budget", "duration", "seeds", "box_trials"))
    switching_settings(args, bool(args.quick))  # validates the switching options too
    if not 0.0 <= args.slope_lean <= 1.0:
        raise UsageError(f"--slope-lean {args.slope_lean}: expected a share of the slope in [0, 1]")
    cfg = pr.paper_settings("slopes", args, budget=budget, duration=duration, seeds=seeds, box=box)
    if args.slope_lean:  # stored only when set, so a folder written before --slope-lean resumes
        cfg["slope_lean"] = args.slope_lean
    return cfg


def switching_settings(args, quick: bool, learning: dict | None = None) -> dict:
    """The switching experiment's settings: on --resume those the command line gives, the
    others as the folder stores them (the gait and the slope lean from the learning runs' stored
    settings ``learning``); the cached switching runs are reused only if these match theirs."""
    presets = common.quick_values(
        args, quick, repeats=2, switch_duration=3.0, pattern_candidates=2, pattern_checks=1
    )
    repeats, duration = presets["repeats"], presets["switch_duration"]
    if not 0 <= args.init_noise <= 0.2:
        raise UsageError(f"--init-noise {args.init_noise}: expected radians in [0, 0.2]")
    if not 0 < duration <= 3600:
        raise UsageError(f"--switch-duration {duration}: expected seconds in (0, 3600]")
    if not 0 <= args.ramp <= MAX_RAMP_S:
        raise UsageError(f"--ramp {args.ramp}: expected seconds in [0, {MAX_RAMP_S:g}]")
    if not 0 < args.switch_target <= MAX_TARGET_M:
        raise UsageError(
            f"--switch-target {args.switch_target}: expected metres in (0, {MAX_TARGET_M:g}]"
        )
    if not 0 <= args.threshold_margin <= 30:
        raise UsageError(f"--threshold-margin {args.threshold_margin}: expected deg in [0, 30]")
    detectors = {}
    outside = args.detector_direction == "outside"
    for transition in TRANSITIONS:
        deg = getattr(args, f"threshold_{transition}")
        if outside and deg is not None:
            raise UsageError(
                f"--threshold-{transition.replace('_', '-')} {deg}: a given threshold needs "
                "--detector-direction measured (the band of 'outside' is measured)"
            )
        d = DetectorConfig(
            threshold_rad=0.0 if deg is None else float(np.radians(deg)),
            direction="outside" if outside else SIGNAL_DIRECTIONS[args.detector_signal][transition],
            filter_s=args.filter,
            hold_s=args.hold,
            arm_after_s=args.arm_after,
            signal=args.detector_signal,
            lower_rad=0.0 if outside else None,
        )
        detectors[transition] = {
            "threshold_deg": deg,
            "direction": d.direction,
            "filter_s": d.filter_s,
            "hold_s": d.hold_s,
            "arm_after_s": d.arm_after_s,
            "signal": d.signal,
        }
    candidates, checks = presets["pattern_candidates"], presets["pattern_checks"]
    return {
        "repeats": repeats,
        "init_noise_rad": args.init_noise,
        "ramp_s": args.ramp,
        "target_m": args.switch_target,
        "duration_s": duration,
        "detectors": detectors,
        "threshold_margin_deg": args.threshold_margin,
        "pattern": args.pattern,
        "pattern_candidates": candidates,
        "pattern_checks": checks,
        # stored only when not the paper's, so switching runs cached before it are reused
        **({"switch_when": args.switch_when} if args.switch_when != SWITCH_WHEN[0] else {}),
        # the learning runs' gait and slope lean (stored only when not the default, so
        # switching runs cached before --gait and --slope-lean are still reused)
        **{k: learning[k] for k in ("gait", "slope_lean") if k in (learning or {})},
    }


def check_settings(cfg: dict) -> None:
    """A dry build of every learning run's trial and optimizer (ValueError names a bad value)."""
    for terrain, _ in RUNS.values():
        make_trial(cfg, terrain)
    pr.check_paper_runs(cfg, [(True, adaptive) for _, adaptive in RUNS.values()])


def terrain_posture(terrain: str, lean_share: float = 0.0) -> dict:
    """A terrain's pattern posture: the ankle offset that keeps the soles on its slope and the
    torso lean into it (``--slope-lean``; 0 by default)."""
    deg = SLOPES[terrain]
    return {
        "ankle_offset_rad": slope_ankle_offset(deg),
        "torso_lean_rad": slope_torso_lean(deg, lean_share),
    }


def make_trial(cfg: dict, terrain: str) -> PatternTrial:
    options = {
        "spec": pr.paper_spec(cfg, terrain),
        "quality": "efficiency",
        **terrain_posture(terrain, cfg.get("slope_lean", 0.0)),
    }
    if "gait" in cfg:
        return GaitPatternTrial(**options, gait=cfg["gait"])
    return PatternTrial(**options)


BOX = "box_uniform"  # the run of --box-trials uniform draws on BOX_TERRAIN


def planned_runs(cfg: dict, out: Path) -> dict:
    """{(seed, run name): PlannedRun} of every learning run, and (None, BOX) for the box."""
    runs = {}
    for seed in cfg["seeds"]:
        for name, (terrain, adaptive) in RUNS.items():
            runs[seed, name] = PlannedRun(
                pr.paper_plan(cfg, seed, qarl=True, adaptive=adaptive),
                make_trial(cfg, terrain),
                pr.seed_dir(out, seed) / name,
                {**cfg, "run": name, "run_seed": seed},
            )
    if cfg.get("box_trials"):
        runs[None, BOX] = PlannedRun(
            pr.box_plan(cfg), make_trial(cfg, BOX_TERRAIN), out / BOX, {**cfg, "run": BOX}
        )
    return runs


def run_all(cfg: dict, out: Path, args, resume: bool) -> dict:
    """Every learning run from scratch on its terrain, side by side: {(seed, name): result}."""
    runs = planned_runs(cfg, out)
    common.say(
        f"[slopes] {len(runs)} runs side by side: {len(RUNS)} runs x seeds "
        f"{cfg['seeds']} x {cfg['budget']} trials, batches of {cfg['batch_size']}"
        + (
            f", and {cfg['box_trials']} uniform trials on {BOX_TERRAIN}"
            if cfg.get("box_trials")
            else ""
        )
    )
    results = execute_many(list(runs.values()), args, resume=resume, physical=physical_of(cfg))
    return dict(zip(runs, results))


def terrain_pattern(terrain: str, result, lean_share: float = 0.0) -> dict:
    """The pattern a terrain's success map gives: its best neuron (§II-F) and posture."""
    rec = result.optimizer.recommend()
    source = "success_map"
    if rec is None:
        longest = max(result.records, key=lambda r: r["metrics"].get("survival_s") or 0.0)
        rec, source = longest["unit"], "longest_survival"
    return {
        "params": [float(v) for v in rec],
        "source": source,
        **terrain_posture(terrain, lean_share),
    }


def candidate_params(result, best: list[float], limit: int) -> list[list[float]]:
    """``best`` (the paper's neuron, §II-F) first, then the success-map neurons nearest to the
    successful trials, best reward first, distinct, at most ``limit``."""
    out = [list(best)]
    if result.optimizer.map_weights() is None:
        return out
    successes = sorted(
        (r for r in result.records if r["success"]), key=lambda r: -float(r["reward"])
    )
    for record in successes:
        if len(out) >= limit:
            break
        unit = result.optimizer.nearest_success_neuron(record["unit"])
        params = [float(v) for v in result.optimizer.to_physical(unit)]
        if not any(np.allclose(params, p) for p in out):
            out.append(params)
    return out[:limit]


def check_walk_specs(sw: dict, terrain: str, params, detector: dict) -> list[SwitchingSpec]:
    """``pattern_checks`` noisy walks of a pattern on its own terrain (the switching walks'
    target, duration and noise, seeds CHECK_SEED0...), no switching."""
    pattern = Pattern(tuple(params), **terrain_posture(terrain, sw.get("slope_lean", 0.0)))
    cfg = DetectorConfig(
        **{k: detector[k] for k in ("filter_s", "hold_s", "arm_after_s", "signal")},
        threshold_rad=0.0,
        direction=detector["direction"],
        lower_rad=0.0 if detector["direction"] == "outside" else None,
    )
    return [
        SwitchingSpec(
            TrialSpec(
                robot="nao",
                terrain=terrain,
                params=tuple(params),
                space="paper",
                duration_s=sw["duration_s"],
                target_m=sw["target_m"],
                lane_m=0.5,
                seed=CHECK_SEED0 + i,
                init_noise_rad=sw["init_noise_rad"],
            ),
            pattern,
            detector=cfg,
            gait=sw.get("gait"),
        )
        for i in range(sw["pattern_checks"])
    ]


def _check_walk(spec: SwitchingSpec) -> dict:
    """A check walk's outcome and the extremes of the detector's filtered signal after arming
    (pitch_min_rad / pitch_max_rad: of the torso pitch or of the ankle correction, whichever
    the detector reads), up to 0.5 s before a fall (the fall itself is not walking)."""
    out = run_switching_trial(spec)
    r = out.result
    until = r.survival_s - 0.5 if r.fell else None
    low, high = (
        filtered_extreme(out.trace, d, spec.detector.arm_after_s, until) for d in ("below", "above")
    )
    return {
        "seed": spec.trial.seed,
        "success": r.success,
        "fell": r.fell,
        "survival_s": r.survival_s,
        "distance_m": r.distance_m,
        "pitch_min_rad": low,
        "pitch_max_rad": high,
    }


def pattern_candidates(sw: dict, terrain: str, result) -> tuple[dict, list]:
    """The paper's neuron (``terrain_pattern``) and the candidates 'reliable' checks."""
    best = terrain_pattern(terrain, result, sw.get("slope_lean", 0.0))
    if sw["pattern"] == "best" or best["source"] != "success_map":
        return best, [best["params"]]
    return best, candidate_params(result, best["params"], sw["pattern_candidates"])


def choose_pattern(sw: dict, terrain: str, best: dict, candidates: list, walks: list) -> dict:
    """The terrain's switching pattern with its check walks: 'best' = the paper's neuron; else
    the candidate with the most successful check walks (ties: candidate order)."""
    tried = []
    for params, mine in zip(candidates, walks):
        tried.append(
            {
                "params": params,
                "successes": sum(w["success"] for w in mine),
                "falls": sum(w["fell"] for w in mine),
                "walks": mine,
            }
        )
        common.say(
            f"[slopes] pattern check on {terrain}: {np.round(params, 3).tolist()} "
            f"{tried[-1]['successes']}/{len(mine)} reach {sw['target_m']} m, "
            f"{tried[-1]['falls']} falls"
        )
    chosen = max(range(len(tried)), key=lambda i: (tried[i]["successes"], -i))
    source = best["source"] if chosen == 0 else "success_map_reliable"
    return {
        "params": tried[chosen]["params"],
        "source": source,
        "ankle_offset_rad": best["ankle_offset_rad"],
        "torso_lean_rad": best["torso_lean_rad"],
        "check": tried[chosen],
        "candidates": [{k: c[k] for k in ("params", "successes", "falls")} for c in tried],
    }


def choose_patterns(sw: dict, results: dict, out: Path, args) -> dict:
    """Per terrain, ``choose_pattern`` on ``results[terrain + "_adaptive"]``, every check walk
    side by side on the runner's executor; cached in patterns.json (reused on the same
    settings)."""
    keys = (
        "pattern",
        "pattern_candidates",
        "pattern_checks",
        "target_m",
        "duration_s",
        "init_noise_rad",
        "slope_lean",  # only when set (patterns cached before --slope-lean are reused)
    )
    key = {k: sw[k] for k in keys if k in sw} | {
        "filters": {
            t: {k: d[k] for k in ("filter_s", "arm_after_s", "signal")}
            for t, d in sw["detectors"].items()
        }
    }
    cache = out / "patterns.json"
    stored = common.read_cache(cache)
    if stored is not None and stored.get("key") == key and isinstance(stored.get("patterns"), dict):
        return stored["patterns"]
    detector = next(iter(sw["detectors"].values()))  # filter, arming, signal are shared
    plans = {t: pattern_candidates(sw, t, results[f"{t}_adaptive"]) for t in SLOPES}
    specs = [
        spec
        for t, (_, cands) in plans.items()
        for params in cands
        for spec in check_walk_specs(sw, t, params, detector)
    ]
    walks = iter(
        pr.run_calls(
            [functools.partial(_check_walk, spec) for spec in specs], args.n_jobs, args.backend
        )
    )
    n = sw["pattern_checks"]
    patterns = {
        t: choose_pattern(sw, t, best, cands, [[next(walks) for _ in range(n)] for _ in cands])
        for t, (best, cands) in plans.items()
    }
    common.write_json(cache, {"key": key, "patterns": patterns})
    return patterns


def calibrate_detectors(sw: dict, patterns: dict) -> dict:
    """Each transition's DetectorConfig fields. With --detector-direction outside, the band of
    the first pattern's own-terrain check walks (``_band_detector``). Otherwise the direction
    is ``DIRECTIONS``' and the threshold is the command line's, else measured: the extreme, towards that direction, of the
    filtered torso pitch in the first pattern's own-terrain check walks, plus the margin.

    Why (measured on the seed-0 maps, issue #8): the former fixed thresholds (+8 deg "above" on
    flat -> up, -6 deg "below" on down -> flat) had both directions reversed. Stepping onto the
    uphill tips the torso back (filtered pitch dips to about -3 deg for ~0.3 s, against >= 0 deg
    on flat), then the NAO gait's ankle PI on the torso pitch (target 0.05 rad) saturates and
    holds the pitch near +1.5 deg while the robot stalls at the slope's foot; walking off the
    downhill tips it forward (filtered +5 deg -> +20 deg in 0.5 s, then the fall).
    Signal against noise (6 noisy walks each, reliable patterns, extreme after arming): flat
    own-terrain minimum / flat -> up minimum within 4 s of the slope, deg: filter 0.1 s
    -3.3..-1.3 / -4.5..-1.8 (overlap); 0.3 s +0.3..+0.8 / -2.2..+0.2; 0.5 s +0.8..+1.3 /
    -1.0..+0.4; 1 s +0.6..+1.6 / +0.3..+0.8. Down10 own-terrain maximum / down -> flat
    maximum: 0.3 s +4.4..+5.6 / +3.2..+4.8: the forward tip before a fall off the downhill
    is no larger than the downhill pattern's own wobble, which makes it fall on the downhill."""
    margin = float(np.radians(sw["threshold_margin_deg"]))
    detectors = {}
    for transition, (first, _) in TRANSITIONS.items():
        d = sw["detectors"][transition]
        if d["direction"] == "outside":
            detectors[transition] = _band_detector(d, patterns[first]["check"]["walks"], margin)
            continue
        key = "pitch_min_rad" if d["direction"] == "below" else "pitch_max_rad"
        seen = [w[key] for w in patterns[first]["check"]["walks"] if w[key] is not None]
        extreme = None if not seen else (min(seen) if d["direction"] == "below" else max(seen))
        if d["threshold_deg"] is not None:
            threshold, source = float(np.radians(d["threshold_deg"])), "command line"
        else:  # no armed walking sample (every check walk fell early): zero +- margin
            base = 0.0 if extreme is None else extreme
            threshold = base - margin if d["direction"] == "below" else base + margin
            source = "measured" if extreme is not None else "unmeasured: upright +- margin"
        fields = {k: d[k] for k in ("direction", "filter_s", "hold_s", "arm_after_s", "signal")}
        DetectorConfig(threshold_rad=threshold, **fields)  # validates
        detectors[transition] = {
            "threshold_rad": threshold,
            **fields,
            "threshold_source": source,
            "own_terrain_extreme_rad": extreme,
        }
    return detectors


def _band_detector(d: dict, walks: list, margin: float) -> dict:
    """An "outside" detector's fields: the band of the own-terrain check walks' filtered
    signal (its min and max after arming), widened by ``margin`` each way (no armed sample:
    zero +- margin)."""
    lows = [w["pitch_min_rad"] for w in walks if w["pitch_min_rad"] is not None]
    highs = [w["pitch_max_rad"] for w in walks if w["pitch_max_rad"] is not None]
    low, high = (min(lows), max(highs)) if lows and highs else (0.0, 0.0)
    fields = {k: d[k] for k in ("direction", "filter_s", "hold_s", "arm_after_s", "signal")}
    DetectorConfig(threshold_rad=high + margin, lower_rad=low - margin, **fields)  # validates
    return {
        "threshold_rad": high + margin,
        "lower_rad": low - margin,
        **fields,
        "threshold_source": "measured band" if lows else "unmeasured: upright +- margin",
        "own_terrain_extreme_rad": [low, high] if lows else None,
    }


def switch_decisions(patterns: dict, results: dict) -> dict:
    """--switch-when no-go: per transition, whether a detected change switches. The pattern
    walking (the first terrain's) is judged by the second terrain's adaptive run's maps: eq. (3)
    at the paper's fixed vigilance (``paper_runs.PAPER_FIXED_VIGILANCE``), go when d_f - d_s is
    above it. Go keeps it walking (those maps place it in the new terrain's success region);
    no-go switches. A run without a success has no success map to vouch for a pattern, so its
    terrain always switches.

    Why (measured on the balanced gait's maps, docs/measurements.md): the downhill pattern walks
    on onto the flat (2 of 60 noisy walks fall) and a switch there adds falls (9 of 60), while
    the flat pattern on the uphill falls (44 of 60) and a switch cuts that; the maps tell the two
    apart: the downhill pattern's margin on the flat maps is positive, the flat pattern's on the
    uphill maps below -0.15, in all three seeds."""
    decisions = {}
    for transition, (first, second) in TRANSITIONS.items():
        optimizer = results[f"{second}_adaptive"].optimizer
        unit = optimizer.to_unit(np.asarray([patterns[first]["params"]], dtype=float))
        margin = float(optimizer.margin(unit)[0])
        successes = int(optimizer.status()["n_success"])
        decisions[transition] = {
            "margin": margin,
            "vigilance": pr.PAPER_FIXED_VIGILANCE,
            "maps_successes": successes,
            "switch": successes == 0 or margin <= pr.PAPER_FIXED_VIGILANCE,
        }
    return decisions


def switching_spec(
    sw: dict, transition: str, patterns: dict, seed: int, switch: bool, record: bool
) -> SwitchingSpec:
    """Run ``seed`` of a transition: every run starts with the initial joint noise (its seed
    draws it); seed 0 is also traced."""
    first, second = TRANSITIONS[transition]
    a, b = patterns[first], patterns[second]
    trial = TrialSpec(
        robot="nao",
        terrain=transition,
        params=tuple(a["params"]),
        space="paper",
        duration_s=sw["duration_s"],
        target_m=sw["target_m"],
        lane_m=0.5,
        seed=seed,
        record=record,
        init_noise_rad=sw["init_noise_rad"],
    )
    after = Pattern(*_posed(b)) if switch and not _kept(sw, transition) else None
    fields = ("threshold_rad", "direction", "filter_s", "hold_s", "arm_after_s", "signal")
    calibrated = sw["calibrated"][transition]
    detector = DetectorConfig(
        **{k: calibrated[k] for k in fields}, lower_rad=calibrated.get("lower_rad")
    )
    before = Pattern(*_posed(a))
    return SwitchingSpec(trial, before, after, detector, sw["ramp_s"], gait=sw.get("gait"))


def _posed(pattern: dict) -> tuple:
    """A stored pattern's (params, ankle offset, torso lean); patterns cached before the lean
    existed have none."""
    lean = pattern.get("torso_lean_rad", 0.0)
    return tuple(pattern["params"]), pattern["ankle_offset_rad"], lean


def _kept(sw: dict, transition: str) -> bool:
    """--switch-when no-go said go: a detected change on ``transition`` keeps the pattern."""
    return not sw.get("decisions", {}).get(transition, {}).get("switch", True)


def _switch_run(spec: SwitchingSpec) -> dict:
    out = run_switching_trial(spec)
    r = out.result
    return {
        "seed": spec.trial.seed,
        "success": r.success,
        "fell": r.fell,
        "failure_reason": r.failure_reason,
        "survival_s": r.survival_s,
        "distance_m": r.distance_m,
        "switch_time_s": out.switch_time_s,
        "trace": out.trace,
    }


SIGNAL_LABELS = {
    "torso_pitch": "filtered torso pitch (deg, + forward)",
    "ankle_correction": "filtered ankle correction (deg, + dorsiflexion)",
}


def switching_study(sw: dict, patterns: dict, out: Path, args) -> tuple[dict, list[Path]]:
    """Per transition: ``repeats`` walks with and without switching, each with initial joint
    noise, all side by side on the runner's executor; falls counted."""
    runs_of, pending = {}, []
    for transition in TRANSITIONS:
        cache = out / f"switching_{transition}.json"
        stored = common.read_cache(cache)
        if (
            stored is not None
            and stored.get("settings") == sw
            and stored.get("patterns") == patterns
            and all(isinstance(stored.get(k), list) for k in ("without", "with"))
        ):  # finished before: not repeated
            runs_of[transition] = stored["without"] + stored["with"]
        else:
            conditions = (False,) if _kept(sw, transition) else (False, True)
            pending += [
                (
                    transition,
                    switching_spec(sw, transition, patterns, seed, switch, record=(seed == 0)),
                )
                for switch in conditions
                for seed in range(sw["repeats"])
            ]
    if pending:
        common.say(
            f"[slopes] switching: {len(pending)} walks "
            f"({sw['repeats']} per transition and condition)"
        )
        done = pr.run_calls(
            [functools.partial(_switch_run, spec) for _, spec in pending], args.n_jobs, args.backend
        )
        for transition in TRANSITIONS:
            mine = [r for (t, _), r in zip(pending, done) if t == transition]
            if mine and _kept(sw, transition):
                # the maps said go: the walks "with switching" never switch, so they are the
                # walks without switching (the same specs), not simulated twice
                mine = mine + copy.deepcopy(mine)
            if mine:
                runs_of[transition] = mine
    summary, paths = {}, []
    for transition in TRANSITIONS:
        s, path = _transition_summary(sw, transition, runs_of[transition], out)
        common.write_json(
            out / f"switching_{transition}.json",
            {
                "settings": sw,
                "patterns": patterns,
                "without": runs_of[transition][: sw["repeats"]],
                "with": runs_of[transition][sw["repeats"] :],
            },
        )
        summary[transition] = s
        paths.append(path)
    return summary, paths


def _transition_summary(sw: dict, transition: str, runs: list[dict], out: Path):
    """Fall counts of a transition's walks and its Fig. 13 (the drawn pair keeps its traces)."""
    without, with_ = runs[: sw["repeats"]], runs[sw["repeats"] :]
    summary = {
        "without": _fall_count(without),
        "with": _fall_count(with_),
        "switch_times_s": [r["switch_time_s"] for r in with_],
        "switched": sum(r["switch_time_s"] is not None for r in with_),
    }
    shown = figure_seed(with_)
    summary["figure_seed"] = shown
    traced = {"without switching": without[shown], "with switching": with_[shown]}
    signal = sw["calibrated"][transition].get("signal", "torso_pitch")
    path = figures.switching_pitch(
        {
            label: {
                "t": r["trace"]["t"],
                "pitch": r["trace"]["filtered"],
                "switch_t": r["switch_time_s"],
                "fell_t": r["survival_s"] if r["fell"] else None,
            }
            for label, r in traced.items()
            if r["trace"] is not None
        },
        out / f"fig13_{transition}.png",
        ylabel=SIGNAL_LABELS[signal],
        threshold=_band_or_threshold(sw["calibrated"][transition]),
        title=f"{transition}, seed {shown}: what the detector reads, with and without "
        "switching (paper Fig. 13)",
    )
    for i, r in enumerate(without + with_):  # keep the drawn pair's traces only
        if i % sw["repeats"] != shown:
            r["trace"] = None
    return summary, path


def _band_or_threshold(calibrated: dict):
    """What Fig. 13 draws of the detector: its threshold, or both ends of its band."""
    if calibrated.get("lower_rad") is None:
        return calibrated["threshold_rad"]
    return (calibrated["lower_rad"], calibrated["threshold_rad"])


def figure_seed(with_runs: list[dict]) -> int:
    """The run Fig. 13 draws: the first that switched (seed 0 if none did)."""
    return next((i for i, r in enumerate(with_runs) if r["switch_time_s"] is not None), 0)


def _spread(result) -> float | None:
    """Size of a learnt success map; None while it has learnt no success (still uniform)."""
    if not any(r["success"] for r in result.records):
        return None
    return pr.map_spread(success_maps(result.optimizer)[0])


def fall_stats(records) -> dict:
    """How a run's trials end: the share that fell and the median survival time (s)."""
    fell = [bool((r.get("metrics") or {}).get("fell")) for r in records]
    survival = [float((r.get("metrics") or {}).get("survival_s") or 0.0) for r in records]
    return {
        "fall_share": float(np.mean(fell)) if records else None,
        "median_survival_s": float(np.median(survival)) if records else None,
    }


def _fall_count(runs: list[dict]) -> dict:
    return {
        "runs": len(runs),
        "falls": sum(r["fell"] for r in runs),
        "successes": sum(r["success"] for r in runs),
        "mean_distance_m": float(np.mean([r["distance_m"] for r in runs])),
        "fall_times_s": [r["survival_s"] for r in runs if r["fell"]],
    }


def table_rows(summary: dict) -> list[dict]:
    per = summary["seeds"]

    def late(name):
        return [per[seed]["runs"][name]["mean_ratio_late"] for seed in per]

    sizes = [(per[seed]["map_spread"]["down10"], per[seed]["map_spread"]["up10"]) for seed in per]
    larger = [d / u for d, u in sizes if d is not None and u is not None and u > 0]
    up_successes = ", ".join(str(per[seed]["runs"]["up10_fixed"]["successes"]) for seed in per)
    rows = [
        {
            "quantity": "N_s/N_f, 10° uphill, fixed s_vig = -0.15 (late mean)",
            "values": late("up10_fixed"),
            "paper": "~0.1",
            "paper_value": 0.1,
            "tolerance": 0.05,
            "note": f"successes per seed: {up_successes}",
        },
        {
            "quantity": "N_s/N_f, 10° uphill, adaptive vigilance (late mean)",
            "values": late("up10_adaptive"),
            "paper": "rising towards 1",
            "note": "",
        },
        {
            "quantity": "N_s/N_f, 10° downhill, fixed (late mean)",
            "values": late("down10_fixed"),
            "paper": "-",
            "note": "not in the paper",
        },
        {
            "quantity": "N_s/N_f, 10° downhill, adaptive (late mean)",
            "values": late("down10_adaptive"),
            "paper": "-",
            "note": "not in the paper",
        },
        {
            "quantity": "success-map size, downhill / uphill (mean std)",
            "values": larger,
            "paper": "downhill > uphill",
            "note": f"downhill larger in {sum(v > 1 for v in larger)} of {len(sizes)} seeds "
            "(a seed without a map on either slope is left out)",
        },
    ]
    rows += fall_rows(per)
    box = summary.get("box")
    if box:
        rows.append(
            {
                "quantity": f"cause: N_s/N_f of uniform draws on {BOX_TERRAIN} (no screening)",
                "values": [box["final_ratio"] if box["failures"] else None],
                "paper": "-",
                "note": f"{box['successes']}/{box['trials']} succeed: the "
                "uphill's success share of Omega",
            }
        )
    return rows + switching_rows(summary)


def fall_rows(per: dict) -> list[dict]:
    """Cause rows of "downhill wider than uphill": how often each slope's adaptive run falls
    (a map can only spread over the successes its slope allows). Absent in a summary written
    before these fields existed."""
    runs = [per[seed]["runs"] for seed in per]
    if not runs or any("fall_share" not in r["up10_adaptive"] for r in runs):
        return []
    rows = []
    for terrain, label in (("down10", "downhill"), ("up10", "uphill")):
        name = f"{terrain}_adaptive"
        survival = [r[name]["median_survival_s"] for r in runs]
        rows.append(
            {
                "quantity": f"cause: share of trials that fall, 10° {label} (adaptive)",
                "values": [r[name]["fall_share"] for r in runs],
                "paper": "-",
                "note": "median survival per seed (s): " + ", ".join(f"{v:.1f}" for v in survival),
            }
        )
    return rows


def switching_rows(summary: dict) -> list[dict]:
    """Falls and arrivals over the switching walks, with and without switching."""
    sw, rows = summary["switching"], []
    calibrated = summary["switching_settings"]["calibrated"]
    decisions = summary["switching_settings"].get("decisions", {})
    for transition, paper_without in (("flat_to_up10", "falls"), ("down10_to_flat", "-")):
        s = sw[transition]
        detector = calibrated[transition]
        signal = detector["signal"] + (
            ", outside its band" if detector["direction"] == "outside" else ""
        )
        rows.append(
            {
                "quantity": f"{transition}: falls without / with switching",
                "ours": f"{s['without']['falls']}/{s['without']['runs']} / "
                f"{s['with']['falls']}/{s['with']['runs']}",
                "paper": f"{paper_without} / no fall",
                "note": f"reach the target {s['without']['successes']} / "
                f"{s['with']['successes']}; switched {s['switched']}/"
                f"{s['with']['runs']}; detector on {signal}{_decision_note(decisions, transition)}",
            }
        )
    return rows


def _decision_note(decisions: dict, transition: str) -> str:
    """--switch-when no-go: what the new terrain's maps said of the walking pattern."""
    d = decisions.get(transition)
    if d is None:
        return ""
    verdict = "switch" if d["switch"] else "keep walking (with = without)"
    return (
        f"; no-go rule: margin {d['margin']:.3g} on the new maps against "
        f"{d['vigilance']:g}, {verdict}"
    )


def _pair(a, b) -> str:
    return f"{common._cell(a)} / {common._cell(b)}"


def _size_note(spread: dict) -> str:
    down, up = spread.get("down10"), spread.get("up10")
    if down is None or up is None:
        return "no map"
    return "agrees" if down > up else "does NOT agree"


def draw(cfg: dict, results: dict, out: Path) -> list[Path]:
    """Figs. 11-12 from the first seed's runs (``results``: {name: result})."""
    maps = {}
    for name, label in (
        ("down10_adaptive", "10° downhill"),
        ("up10_adaptive", "10° uphill"),
        ("flat_adaptive", "flat"),
    ):
        weights, _ = success_maps(results[name].optimizer)
        maps[label] = (weights, pr.success_units(results[name].records))
    paths = [
        figures.success_maps_3d(
            maps,
            pr.PAPER_NAMES,
            out / "fig11_success_maps.png",
            title="success maps per terrain (paper Fig. 11)",
        )
    ]
    for terrain in ("up10", "down10"):
        paths.append(
            figures.ratio_curves(
                {
                    "adaptive vigilance": results[f"{terrain}_adaptive"].records,
                    "fixed s_vig = -0.15": results[f"{terrain}_fixed"].records,
                },
                out / f"fig12_ratio_{terrain}.png",
                title=f"N_s/N_f on {terrain} (paper Fig. 12)",
                reference={"paper fixed uphill ~0.1": 0.1} if terrain == "up10" else None,
            )
        )
    return paths


# options a resume may change: the switching experiment after the learnt maps (module docstring)
SWITCHING_OPTIONS = (
    "repeats",
    "init_noise",
    *(f"threshold_{t}" for t in TRANSITIONS),
    "threshold_margin",
    "hold",
    "filter",
    "arm_after",
    "pattern",
    "pattern_candidates",
    "pattern_checks",
    "ramp",
    "switch_target",
    "switch_duration",
    "detector_signal",
    "detector_direction",
    "switch_when",
)


def main(argv=None) -> int:
    return common.run_study(_main, argv, "python -m studies.slopes")


def _main(argv=None) -> int:
    args, out, cfg, resume, watch = common.begin_study(
        build_parser(),
        argv,
        "slopes",
        settings,
        check=check_settings,
        resume_may_change=SWITCHING_OPTIONS,
    )
    switching_settings(args, cfg["quick"])  # a resume's switching options, checked first
    if resume:  # study.json says which switching options this session runs with
        common.store_resume_settings(out, {}, args, SWITCHING_OPTIONS)
    common.say(
        f"slopes study (QARL paper §V-VI): {len(RUNS)} learning runs x {cfg['budget']} "
        f"trials x {len(cfg['seeds'])} seeds, the {cfg.get('gait', 'default')} gait, then "
        f"switching walks -> {out}"
    )
    all_results = run_all(cfg, out, args, resume)
    first = cfg["seeds"][0]
    results = {name: all_results[first, name] for name in RUNS}  # the switching maps
    sw = switching_settings(args, cfg["quick"], cfg)
    patterns = choose_patterns(sw, results, out, args)
    sw["calibrated"] = calibrate_detectors(sw, patterns)
    if sw.get("switch_when") == "no-go":
        sw["decisions"] = switch_decisions(patterns, results)
    summary = {
        "study": "slopes",
        "settings": cfg,
        "switching_seed": first,
        "seeds": {seed: seed_summary(all_results, seed) for seed in cfg["seeds"]},
        "patterns": patterns,
    }
    if (None, BOX) in all_results:
        box = all_results[None, BOX].records
        summary["box"] = {**pr.ratio_stats(box), "simulations": robustness.simulations(box)}
    checked = CHECKED
    summary["robustness"] = robustness.check_run(
        make_trial(cfg, RUNS[checked][0]),
        results[checked],
        checked,
        say=lambda t: common.say(f"[slopes] {t}"),
    )
    summary["simulations"] = (
        sum(robustness.simulations(r.records) for r in all_results.values())
        + summary["robustness"]["simulations"]
    )
    summary["switching_settings"] = sw
    summary["switching"], switch_figs = switching_study(sw, patterns, out, args)
    figures = draw(cfg, results, out) + switch_figs
    return pr.finish(summary, cfg, table_rows(summary), PAPER, figures, out, watch)


def seed_summary(all_results: dict, seed: int) -> dict:
    return {
        "runs": {
            name: {
                **pr.ratio_stats(all_results[seed, name].records),
                "simulations": robustness.simulations(all_results[seed, name].records),
                "final_vigilance": all_results[seed, name].optimizer.status().get("vigilance"),
                **pr.saturation_causes(all_results[seed, name].records),
                **fall_stats(all_results[seed, name].records),
            }
            for name in RUNS
        },
        "map_spread": {t: _spread(all_results[seed, f"{t}_adaptive"]) for t in SLOPES},
    }


if __name__ == "__main__":
    # run the imported module, so classes stored in a run's identity are named studies.slopes.*
    # whether the study was started with python -m or from Python (a resume then matches)
    from studies import slopes as _study

    sys.exit(_study.main())
