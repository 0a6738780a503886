"""The trial: one robot, one terrain, one CPG parameter vector, one PyBullet DIRECT client.

``run_trial(spec)`` is a module-level function (picklable for joblib).  Every physics step it reads
the joint states and the torso pose, accounts the energy and checks the lane and the finish line;
every control step (``robot.control_period_s``, default every physics step) it also checks for a
fall or instability, reads the contacts and the centre of mass, builds ``cpg.Sensors``, steps the
CPG and lets the robot apply its commands.
The walk starts from the initial posture (soles flat on the ground, torso upright), the CPG's
output blended in over ``spec.startup_ramp_s``.

Every control step the loaded feet also feed ``robots.strides.StrideLog`` (touch-downs, strides,
``steady``); ``spec.push_mps`` pushes the torso sideways for 0.1 s from ``spec.push_at_s``;
``spec.animate`` writes an animated GIF (camera following the torso).

The trial's parts: ``robots.world`` builds the world, ``robots.sensing`` reads it and judges a
fall, this module runs the loop, ``robots.result`` makes the ``TrialResult``.

Fall: torso CoM below ``robot.torso_fall_height_m`` above the ground under it, torso tilt from the
vertical above ``robot.max_tilt_rad``, or a link other than ``robot.foot_links`` touching the
ground.  Non-finite or huge states end the trial as
"unstable", never as a success.  Success is hard: the torso reached ``target_m`` along the surface
in +x, inside the lane |y| <= lane_m, before ``duration_s`` and without a fall or leaving the lane.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from robots.base import RobotModel
from robots.registry import make_robot
from robots.result import trial_result, wrap_angle
from robots.sensing import (
    ground_contacts,
    instability,
    link_states,
    non_foot_contact,
    positions_velocities,
    sense,
    torso_fall,
)
from robots.spec import Perturbations, TrialResult, TrialSpec
from robots.strides import StrideLog
from robots.terrain import Terrain
from robots.world import World, build_world, bullet_client, initial_posture

RENDER_PERIOD_S = 0.25  # filmstrip frame interval (at least)
MAX_FRAMES = 24  # longer trials space their frames out to this many
PUSH_S = 0.1  # a lateral push (spec.push_mps) lasts this long
# A pushed trial does not end at the target before this long after its push, and succeeds only if
# up and in the lane until then (or to its end): a run over before the push tests nothing.
PUSH_RECOVERY_S = 5.0


# ------------------------------------------------------------------------------------- world


# ----------------------------------------------------------------------------------- sensing


# -------------------------------------------------------------------------------------- CPG
def cpg_for(spec_params: tuple, space: str, robot: RobotModel):
    """The CPG network for the normalised parameters in the named space."""
    from cpg.network import CPGNetwork
    from cpg.spaces import get_space

    config = get_space(space).to_config(np.asarray(spec_params, dtype=float), robot.cpg_config())
    return CPGNetwork(config)


# ------------------------------------------------------------------------------------ the run
@dataclass
class _Tally:
    energy: float = 0.0
    energy_at_target: float | None = None
    time_to_target: float | None = None
    max_lateral: float = 0.0


def run_trial(spec: TrialSpec, robot: RobotModel | None = None) -> TrialResult:
    """Run ``spec`` (and its robust re-runs, if any) and return what happened.

    ``robot``: a robot model to run instead of the registered ``spec.robot`` (e.g. a compliant
    humanoid with other design constants, ``studies.design``); its name must be ``spec.robot``.
    """
    if not isinstance(spec, TrialSpec):
        raise ValueError(f"run_trial needs a TrialSpec, got {type(spec).__name__}")
    if robot is not None and getattr(robot, "name", None) != spec.robot:
        raise ValueError(
            f"run_trial: robot {getattr(robot, 'name', robot)!r} does not match "
            f"spec.robot {spec.robot!r}"
        )
    return run_robust(spec, lambda s: _run_single(s, robot))


def run_robust(spec: TrialSpec, single: Callable[[TrialSpec], TrialResult]) -> TrialResult:
    """``single(spec)`` and, if ``spec.robust`` is set, ``single`` of every perturbed spec
    (``perturbed_specs``, robust=None) gathered into the nominal result's robust fields.

    ``run_trial`` passes its own single run; a study with its own controller (e.g. the slopes'
    pattern trials, ``robots.switching``) passes one that runs it.
    """
    nominal = single(spec)
    if spec.robust is None:
        return nominal
    runs = [_summary("nominal", nominal)]
    if nominal.success or not spec.robust.stop_at_failure:
        for label, variant in perturbed_specs(spec, spec.robust):
            runs.append(_summary(label, single(variant)))
            if spec.robust.stop_at_failure and not runs[-1]["success"]:
                break
    passed = sum(r["success"] for r in runs)
    complete = len(runs) == spec.robust.count() + 1
    return replace(
        nominal,
        robust_success=complete and passed == len(runs),
        robust_passed=passed,
        robust_total=len(runs),
        robust_runs=tuple(runs),
        simulations=len(runs),
    )


def _summary(label: str, res: TrialResult) -> dict:
    return {
        "variant": label,
        "success": res.success,
        "failure_reason": res.failure_reason,
        "fall_reason": res.fall_reason,
        "distance_m": res.distance_m,
        "survival_s": res.survival_s,
        "steady": res.steady,
    }


_DEFAULT_SET = Perturbations()  # a label names a size only where it is not this set's


def _size(p: Perturbations, name: str, unit: str) -> str:
    """A variant label's size suffix, only where the size is not the default set's (so the
    default set's labels stay "jitter0", "noise1")."""
    value = getattr(p, name)
    return "" if value == getattr(_DEFAULT_SET, name) else f" ({value:g}{unit})"


def perturbed_specs(spec: TrialSpec, p: Perturbations):
    """(label, spec) of every perturbed run of ``spec``, in the order of ``Perturbations``."""
    base = replace(spec, robust=None, record=False, render=None, animate=None)
    rng = np.random.default_rng(spec.seed)
    mu = spec.friction if spec.friction is not None else spec.resolved_terrain().friction
    for s in p.friction_scales:
        yield f"friction x{s:g}", replace(base, friction=mu * s)
    for k in range(p.n_jitter):
        jittered = np.clip(
            np.array(spec.params) + rng.normal(0.0, p.jitter_sigma, len(spec.params)), 0, 1
        )
        yield (
            f"jitter{k}{_size(p, 'jitter_sigma', '')}",
            replace(base, params=tuple(float(v) for v in jittered)),
        )
    if p.init_noise_rad > 0:
        for k in range(p.n_init_noise):
            yield (
                f"noise{k}{_size(p, 'init_noise_rad', ' rad')}",
                replace(base, init_noise_rad=p.init_noise_rad, seed=int(rng.integers(0, 2**31))),
            )
    if p.push_mps:
        at = p.push_at * spec.duration_s
        when = "" if p.push_at == _DEFAULT_SET.push_at else f" at {at:g} s"
        yield f"push {p.push_mps:g} m/s{when}", replace(base, push_mps=p.push_mps, push_at_s=at)
    for dt in p.dts:
        yield f"dt={dt:.6g}", replace(base, dt=dt)
    for deg in p.slopes_deg:
        yield f"slope {deg:+g} deg", replace(base, terrain=spec.resolved_terrain().tilted(deg))
    for scale in p.torso_mass_scales:
        yield f"torso mass x{scale:g}", replace(base, torso_mass_scale=scale)
    if p.walk_factor:
        long = spec.duration_s * p.walk_factor
        yield (
            f"walk x{p.walk_factor:g}",
            replace(base, duration_s=long, settle_s=long, stop_at_target=False),
        )


def _run_single(spec: TrialSpec, robot: RobotModel | None = None) -> TrialResult:
    robot = make_robot(spec.robot) if robot is None else robot
    if spec.dt is not None:
        robot = robot.with_dt(spec.dt)
    terrain = spec.resolved_terrain()
    return simulate(
        spec, robot, cpg_for(spec.params, spec.space, robot), initial_posture(robot, terrain)
    )


def simulate(spec: TrialSpec, robot: RobotModel, controller, q0: np.ndarray) -> TrialResult:
    """One run of ``spec`` on ``robot`` from posture ``q0`` in its own PyBullet client.

    ``controller`` stands where the CPG network stands: ``controller.step(dt, sensors)`` returns
    the joint targets (12,) each control step. ``run_trial`` passes the CPG network of
    ``spec.params``; ``robots.switching`` passes its pattern-switching controller.
    ``spec.init_noise_rad`` perturbs ``q0`` (seeded by ``spec.seed``).
    """
    terrain = spec.resolved_terrain()
    if spec.init_noise_rad > 0:
        q0 = q0 + np.random.default_rng(spec.seed).normal(0.0, spec.init_noise_rad, q0.shape)
        q0 = np.clip(q0, [j.lower for j in robot.joints], [j.upper for j in robot.joints])
    client = bullet_client()
    try:
        world = build_world(client, robot, terrain, spec.friction, q0, spec.torso_mass_scale)
        frames = [] if spec.render else None
        gif = [] if spec.animate else None
        t0, cpu0 = time.perf_counter(), time.process_time()
        outcome = _simulate(world, terrain, controller, spec, frames, q0, gif)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        if spec.render:
            from robots.render import save_filmstrip

            params = ", ".join(f"{p:.3g}" for p in spec.params)
            save_filmstrip(frames, spec.render, title=f"{spec.robot} {terrain.name} ({params})")
        if spec.animate:
            from robots.render import gif_period, save_gif

            save_gif(gif, spec.animate, gif_period(spec.duration_s))
    finally:
        client.disconnect()
    return trial_result(spec, robot, terrain, outcome, wall, cpu)


def _simulate(
    world: World,
    terrain: Terrain,
    network,
    spec: TrialSpec,
    frames,
    q0: np.ndarray,
    gif: list | None = None,
) -> dict:
    c, robot, body, ids = world.client, world.robot, world.body, world.joint_ids
    dt = robot.dt
    n_steps = int(round(spec.duration_s / dt))
    control_every = control_steps(robot)
    control_dt = control_every * dt
    coef = copper_coefficients(robot)
    coef_array = np.array(coef)  # np.dot would convert the list on every call
    readback = robot.applied_torque_readback
    every_step = robot.command_every_step
    start_pos, start_quat = c.getBasePositionAndOrientation(body)
    start_x, start_y = start_pos[0], start_pos[1]
    start_s = terrain.surface_position(start_x)
    start_yaw = c.getEulerFromQuaternion(start_quat)[2]
    start_posture = np.asarray(q0, dtype=float)
    ramp_steps = int(round(spec.startup_ramp_s / dt))
    fall_z, cos_tilt = robot.torso_fall_height_m, math.cos(robot.max_tilt_rad)
    tally = _Tally()
    trace = (
        {"t": [], "x": [], "y": [], "z": [], "roll": [], "pitch": [], "yaw": []}
        if spec.record
        else None
    )
    period = max(RENDER_PERIOD_S, spec.duration_s / MAX_FRAMES)
    render_every = max(1, int(round(period / dt))) if frames is not None else 0
    if gif is not None:
        from robots.render import gif_period

        gif_every = max(1, int(round(gif_period(spec.duration_s) / dt)))
    fall_reason, failure, step = "", "", 0
    strides = StrideLog(len(world.foot_ids))
    push_from = int(round(spec.push_at_s / dt))
    push_to = push_from + int(round(PUSH_S / dt)) if spec.push_mps else -1
    push_force = (0.0, world.total_mass * spec.push_mps / PUSH_S, 0.0)  # +y, Δv = push_mps
    settle_steps = int(round(spec.settle_s / dt))
    settle_end = n_steps + 1  # the step by which a success has settled
    hold_end = min(n_steps, push_to + int(round(PUSH_RECOVERY_S / dt))) if spec.push_mps else 0
    power = 0.0  # copper power of the commanded torques
    x, y = start_x, start_y
    while step < n_steps:
        states = c.getJointStates(body, ids)
        if readback and step > 0:
            power = applied_power(coef, states)
            tally.energy += power * dt  # eq. (11), applied torques
        elif step > 0:
            tally.energy += power * dt  # eq. (11), commanded torques
        pos, quat = c.getBasePositionAndOrientation(body)
        x, y, z = pos
        control = step % control_every == 0
        if control:  # fall and stability checks at the control rate (every ≤ 10 ms)
            fall_reason = instability(c, body, states, pos) or torso_fall(
                terrain, pos, quat, fall_z, cos_tilt
            )
            if not fall_reason:
                contacts = ground_contacts(world)
                fall_reason = non_foot_contact(world, contacts)
        if fall_reason:
            failure = "unstable" if fall_reason == "unstable" else "fell"
            break
        dy = abs(y - start_y)
        if dy > tally.max_lateral:
            tally.max_lateral = dy
        if dy > spec.lane_m:
            failure = "left_lane"
            break
        if tally.time_to_target is None and terrain.surface_position(x) - start_s >= spec.target_m:
            tally.time_to_target, tally.energy_at_target = step * dt, tally.energy
            settle_end = step + settle_steps
        if spec.stop_at_target and step >= settle_end and step >= hold_end:
            break
        if trace is not None:
            _record(trace, c, step * dt, pos, quat)
        if frames is not None and step % render_every == 0:
            from robots.render import camera_frame

            frames.append((step * dt, camera_frame(c, pos, robot.height_m)))
        if gif is not None and step % gif_every == 0:
            from robots.render import camera_frame

            gif.append((step * dt, camera_frame(c, pos, robot.height_m), pos[0]))
        if control:
            q, qd = positions_velocities(states)
            links = link_states(world)  # the sensors' and the stride log's, one query
            sensors = sense(
                world, q, quat, contacts, _heading(c, quat, start_yaw), pos[1] - start_y, pos, links
            )
            strides.update(
                step * dt,
                (sensors.left_contact > 0, sensors.right_contact > 0),
                lambda i: terrain.surface_position(links[world.foot_rows[i]][0][0]),
            )
            q_cpg = network.step(control_dt, sensors)
            if step < ramp_steps:  # blend from the initial posture into the CPG's output
                q_cpg = start_posture + (step / ramp_steps) * (q_cpg - start_posture)
            q_target = robot.reflexes(sensors, q_cpg)
            commanded = robot.command(c, body, ids, q_target, q, qd)
            if not readback:
                power = commanded_power(coef_array, commanded)
        elif every_step:  # the joint-level law between control steps, latest targets
            q, qd = positions_velocities(states)
            commanded = robot.command(c, body, ids, q_target, q, qd)
            if not readback:
                power = commanded_power(coef_array, commanded)
        if push_from <= step < push_to:  # external forces last one step: re-apply each
            c.applyExternalForce(body, -1, push_force, pos, c.WORLD_FRAME)
        c.stepSimulation()
        step += 1
    else:  # ran the full duration: account the last step, then read the final pose
        if readback:
            power = applied_power(coef, c.getJointStates(body, ids))
        tally.energy += power * dt
        x, y = c.getBasePositionAndOrientation(body)[0][:2]
    end_quat = c.getBasePositionAndOrientation(body)[1]
    heading = _heading(c, end_quat, start_yaw)
    settled = tally.time_to_target is not None and (
        not failure or step >= max(settle_end, hold_end)
    )
    return {
        "steps": step,
        "fall_reason": fall_reason,
        "failure": failure,
        "tally": tally,
        "settled": settled,
        "distance": terrain.surface_position(x) - start_s,
        "lateral": y - start_y,
        "heading": heading,
        "trace": trace,
        "strides": strides.strides(),
        "stance_slip_share": strides.stance_slip_share(),
    }


def copper_coefficients(robot: RobotModel) -> list[float]:
    """R_i / (k_t g)_i² per joint: the copper power P = Σ R_i I_i² with I_i = τ_i / (k_t g),
    eq. (10), is Σ coef_i τ_i²."""
    return [
        j.motor.resistance_ohm / (j.motor.torque_constant_nm_per_a * j.motor.gear_ratio) ** 2
        for j in robot.joints
    ]


def applied_power(coef: list[float], states) -> float:
    """Copper power (W) of the applied joint torques read back (getJointStates' 4th field),
    summed in joint order as plain floats (a list, not a generator: cheaper at 12 terms)."""
    return sum([k * s[3] * s[3] for k, s in zip(coef, states)])


def commanded_power(coef: np.ndarray, torques: np.ndarray) -> float:
    """Copper power (W) of the commanded joint torques."""
    return float(np.dot(coef, np.square(torques)))


def _heading(c, quat, start_yaw: float) -> float:
    """The torso's yaw since the start (rad, + = turned left)."""
    return wrap_angle(c.getEulerFromQuaternion(quat)[2] - start_yaw)


def control_steps(robot: RobotModel) -> int:
    """Physics steps per control step: robot.control_period_s / dt, at least 1."""
    period = robot.control_period_s
    return 1 if period is None else max(1, int(round(period / robot.dt)))


def _record(trace: dict, c, t: float, pos, quat) -> None:
    roll, pitch, yaw = c.getEulerFromQuaternion(quat)
    for key, val in zip(trace, (t, pos[0], pos[1], pos[2], roll, pitch, yaw)):
        trace[key].append(float(val))
