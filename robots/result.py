"""A finished trial's ``TrialResult``: outcome, distance, energy, speed and the stride summary."""

from __future__ import annotations

import math

from robots.base import RobotModel
from robots.spec import TrialResult, TrialSpec
from robots.strides import judge
from robots.terrain import Terrain


def trial_result(
    spec: TrialSpec, robot: RobotModel, terrain: Terrain, out: dict, wall: float, cpu: float
) -> TrialResult:
    tally, dt, steps = out["tally"], robot.dt, out["steps"]
    reached = tally.time_to_target is not None
    success = out["settled"]  # reached the line and stayed up settle_s after it
    if not success and not out["failure"]:
        out["failure"] = "short"
    fell = out["failure"] in ("fell", "unstable")
    gait = judge(out["strides"], walked_through=out["failure"] in ("", "short"))
    survival = steps * dt
    window = tally.time_to_target if reached else survival
    energy = tally.energy_at_target if reached else tally.energy
    distance = spec.target_m if reached else out["distance"]
    v_a = distance / window if window > 0 else 0.0  # eq. (12)
    kinetic = 0.5 * robot.mass_kg * v_a**2  # eq. (12)
    efficiency = kinetic / energy if energy > 0 else 0.0  # eq. (13)
    return TrialResult(
        success=bool(success),
        fell=fell,
        fall_reason=out["fall_reason"],
        failure_reason="" if success else out["failure"],
        survival_s=survival,
        distance_m=float(out["distance"]),
        time_to_target_s=tally.time_to_target,
        speed_mps=float(v_a),
        lateral_m=float(out["lateral"]),
        max_lateral_m=float(tally.max_lateral),
        heading_rad=float(out["heading"]),
        energy_J=float(energy),
        kinetic_J=float(kinetic),
        efficiency=float(efficiency),
        robot=spec.robot,
        terrain=terrain.name,
        params=spec.params,
        space=spec.space,
        seed=spec.seed,
        dt=dt,
        steps=steps,
        wall_s=wall,
        cpu_s=cpu,
        steps_per_s=steps / wall if wall > 0 else 0.0,
        trace=out["trace"],
        n_strides=gait["n_strides"],
        stride_times_s=tuple(gait["stride_times_s"]),
        stride_lengths_m=tuple(gait["stride_lengths_m"]),
        stride_feet=tuple(gait["stride_feet"]),
        stride_end_s=tuple(gait["stride_end_s"]),
        stride_time_cv=gait["stride_time_cv"],
        stride_length_cv=gait["stride_length_cv"],
        stride_time_mean_s=gait["stride_time_mean_s"],
        stride_length_mean_m=gait["stride_length_mean_m"],
        stride_alternation=gait["stride_alternation"],
        stance_slip_share=out["stance_slip_share"],
        steady=gait["steady"],
    )


def wrap_angle(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi
