"""The trial: one robot, one terrain, one CPG parameter vector, one PyBullet DIRECT client.

``run_trial(spec)`` is a module-level function (picklable for joblib).  Every physics step it reads
the joint states and the torso pose, accounts the energy and checks the lane and the finish line;
every control step (``robot.control_period_s``, default every physics step) it also checks for a
fall or instability, reads the contacts and the centre of mass, builds ``cpg.Sensors``, steps the
CPG and lets the robot apply its commands.
The walk starts from the initial posture (soles flat on the ground, torso upright), the CPG's
output blended in over ``spec.ramp_s``.

Every control step the loaded feet also feed ``robots.strides.StrideLog`` (touch-downs, strides,
``steady``); ``spec.push_mps`` pushes the torso sideways for 0.1 s from ``spec.push_at_s``;
``spec.animate`` writes an animated GIF (camera following the torso).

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
from robots.spec import Perturbations, TrialResult, TrialSpec
from robots.strides import StrideLog, judge
from robots.terrain import Terrain

MAX_JOINT_SPEED = 100.0           # rad/s: beyond this the simulation is numerically unstable
MAX_BASE_SPEED = 20.0             # m/s
SPAWN_CLEARANCE_M = 0.002         # sole above the ground at spawn
RENDER_PERIOD_S = 0.25            # filmstrip frame interval (at least)
MAX_FRAMES = 24                   # longer trials space their frames out to this many
PUSH_S = 0.1                      # a lateral push (spec.push_mps) lasts this long


# ------------------------------------------------------------------------------------- world
@dataclass
class World:
    client: object
    robot: RobotModel
    body: int
    joint_ids: list
    ground_ids: set
    foot_ids: tuple
    link_masses: np.ndarray       # (n_links + 1,) base first
    link_ids: list
    torso_com_offset: np.ndarray  # base CoM in the torso link frame

    def __post_init__(self) -> None:
        self.link_mass_list = [float(m) for m in self.link_masses]
        self.total_mass = float(sum(self.link_mass_list))
        self.foot_rows = [self.link_ids.index(f) for f in self.foot_ids]   # in getLinkStates


class CachedClient:
    """A BulletClient whose bound methods are looked up once (BulletClient builds a new
    functools.partial on every attribute access, a few µs per call in the hot loop)."""

    def __init__(self, client) -> None:
        self._client = client

    def __getattr__(self, name: str):
        value = getattr(self._client, name)
        setattr(self, name, value)
        return value


def bullet_client():
    """A fresh DIRECT client (method lookups cached); PyBullet's C-level banner on stdout is swallowed (stdout stays JSON)."""
    import os
    import sys
    import pybullet
    from pybullet_utils.bullet_client import BulletClient
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            client = BulletClient(connection_mode=pybullet.DIRECT)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return CachedClient(client)


def build_world(client, robot: RobotModel, terrain: Terrain, friction: float | None,
                q0: np.ndarray) -> World:
    client.setGravity(0, 0, -9.81)
    client.setTimeStep(robot.dt)
    ground = set(terrain.build(client, friction))
    body = robot.load(client, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    names = {client.getJointInfo(body, i)[1].decode(): i for i in range(client.getNumJoints(body))}
    missing = [n for n in robot.joint_names if n not in names]
    if missing:
        raise ValueError(f"robot {robot.name!r} URDF lacks joints {missing}")
    joint_ids = [names[n] for n in robot.joint_names]
    link_names = {client.getJointInfo(body, i)[12].decode(): i for i in range(client.getNumJoints(body))}
    foot_ids = tuple(link_names[n] for n in robot.foot_links)
    link_ids = list(range(client.getNumJoints(body)))
    masses = np.array([client.getDynamicsInfo(body, i)[0] for i in [-1] + link_ids])
    offset = np.array(client.getDynamicsInfo(body, -1)[3])
    for jid, angle in zip(joint_ids, q0):
        client.resetJointState(body, jid, float(angle), 0.0)
    world = World(client, robot, body, joint_ids, ground, foot_ids, masses, link_ids, offset)
    _place_on_ground(world, terrain)
    robot.prepare(client, body, joint_ids)
    return world


def _place_on_ground(world: World, terrain: Terrain) -> None:
    """Put the lowest foot point SPAWN_CLEARANCE_M above the surface at x = 0, torso upright.

    resetBasePositionAndOrientation sets the base *CoM* frame: shift by the CoM offset.
    """
    c, body = world.client, world.body
    lowest = min(c.getAABB(body, f)[0][2] for f in world.foot_ids)
    com = np.array(c.getBasePositionAndOrientation(body)[0])
    torso_origin = com - world.torso_com_offset
    heel = min(c.getAABB(body, f)[0][0] for f in world.foot_ids) - torso_origin[0]
    toe = max(c.getAABB(body, f)[1][0] for f in world.foot_ids) - torso_origin[0]
    # soles flat on the slope (see initial_posture): the lowest sole point is the heel uphill,
    # the toe downhill, and it must sit on the ground below it
    ground_z = terrain.height(heel if terrain.slope_rad(0.0) >= 0 else toe)
    dz = ground_z + SPAWN_CLEARANCE_M - lowest
    target_origin = np.array([0.0, 0.0, torso_origin[2] + dz])
    c.resetBasePositionAndOrientation(body, (target_origin + world.torso_com_offset).tolist(),
                                      (0.0, 0.0, 0.0, 1.0))


# ----------------------------------------------------------------------------------- sensing
def centre_of_mass(world: World, link_states: list | None = None) -> tuple[float, float, float]:
    """The whole body's CoM; ``link_states`` = getLinkStates(body, world.link_ids) if at hand."""
    c = world.client
    base = c.getBasePositionAndOrientation(world.body)[0]
    masses = world.link_mass_list
    sx, sy, sz = (masses[0] * v for v in base)
    if link_states is None:
        link_states = c.getLinkStates(world.body, world.link_ids)
    for m, st in zip(masses[1:], link_states):
        p = st[0]
        sx += m * p[0]
        sy += m * p[1]
        sz += m * p[2]
    total = world.total_mass
    return sx / total, sy / total, sz / total


def _ground_contacts(world: World) -> list:
    """(link index, normal force) of every robot-ground contact."""
    ground = world.ground_ids
    return [(cp[3], cp[9]) for cp in world.client.getContactPoints(bodyA=world.body) if cp[2] in ground]


def _support_centre(feet: list, loaded: tuple) -> tuple[float, float]:
    """Mean position of the loaded feet (of both when none is loaded)."""
    chosen = [f for f, on in zip(feet, loaded) if on] or feet
    n = len(chosen)
    return sum(f[0] for f in chosen) / n, sum(f[1] for f in chosen) / n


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
        raise ValueError(f"run_trial: robot {getattr(robot, 'name', robot)!r} does not match "
                         f"spec.robot {spec.robot!r}")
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
    return replace(nominal, robust_success=complete and passed == len(runs), robust_passed=passed,
                   robust_total=len(runs), robust_runs=tuple(runs), simulations=len(runs))


def _summary(label: str, res: TrialResult) -> dict:
    return {"variant": label, "success": res.success, "failure_reason": res.failure_reason,
            "fall_reason": res.fall_reason, "distance_m": res.distance_m,
            "survival_s": res.survival_s, "steady": res.steady}


def perturbed_specs(spec: TrialSpec, p: Perturbations):
    """(label, spec) of every perturbed run of ``spec``, in the order of ``Perturbations``."""
    base = replace(spec, robust=None, record=False, render=None, animate=None)
    rng = np.random.default_rng(spec.seed)
    mu = spec.friction if spec.friction is not None else spec.resolved_terrain().friction
    for s in p.friction_scales:
        yield f"friction x{s:g}", replace(base, friction=mu * s)
    for k in range(p.n_jitter):
        jittered = np.clip(np.array(spec.params) + rng.normal(0.0, p.jitter_sigma, len(spec.params)), 0, 1)
        yield f"jitter{k}", replace(base, params=tuple(float(v) for v in jittered))
    if p.init_noise_rad > 0:
        for k in range(p.n_init_noise):
            yield f"noise{k}", replace(base, init_noise_rad=p.init_noise_rad,
                                       seed=int(rng.integers(0, 2**31)))
    if p.push_mps:
        yield f"push {p.push_mps:g} m/s", replace(base, push_mps=p.push_mps,
                                                  push_at_s=p.push_at * spec.duration_s)
    for dt in p.dts:
        yield f"dt={dt:.6g}", replace(base, dt=dt)
    if p.walk_factor:
        long = spec.duration_s * p.walk_factor
        yield f"walk x{p.walk_factor:g}", replace(base, duration_s=long, settle_s=long,
                                                 stop_at_target=False)


def _run_single(spec: TrialSpec, robot: RobotModel | None = None) -> TrialResult:
    robot = make_robot(spec.robot) if robot is None else robot
    if spec.dt is not None:
        robot = robot.with_dt(spec.dt)
    terrain = spec.resolved_terrain()
    return simulate(spec, robot, cpg_for(spec.params, spec.space, robot),
                    initial_posture(robot, terrain))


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
        world = build_world(client, robot, terrain, spec.friction, q0)
        frames = [] if spec.render else None
        gif = [] if spec.animate else None
        t0, cpu0 = time.perf_counter(), time.process_time()
        outcome = _simulate(world, terrain, controller, spec, frames, q0, gif)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        if spec.render:
            from robots.render import save_filmstrip
            save_filmstrip(frames, spec.render, title=f"{spec.robot} {terrain.name} {spec.params}")
        if spec.animate:
            from robots.render import gif_period, save_gif
            save_gif(gif, spec.animate, gif_period(spec.duration_s))
    finally:
        client.disconnect()
    return _result(spec, robot, terrain, outcome, wall, cpu)


def initial_posture(robot: RobotModel, terrain: Terrain) -> np.ndarray:
    """The stance with the soles flat on the ground at the start: on a slope the ankles pitch by
    the slope (toes up uphill) while the torso stays upright."""
    q0 = robot.stance_vector()
    slope = terrain.slope_rad(0.0)
    if slope:
        for name in ("l_ankle_pitch", "r_ankle_pitch"):
            i = robot.joint_names.index(name)
            spec_ = robot.joints[i]
            q0[i] = min(max(q0[i] - slope, spec_.lower), spec_.upper)   # +y pitch: toes up < 0
    return q0


def _simulate(world: World, terrain: Terrain, network, spec: TrialSpec, frames, q0: np.ndarray,
              gif: list | None = None) -> dict:
    c, robot, body, ids = world.client, world.robot, world.body, world.joint_ids
    dt = robot.dt
    n_steps = int(round(spec.duration_s / dt))
    control_every = control_steps(robot)
    control_dt = control_every * dt
    coef = [j.motor.resistance_ohm / (j.motor.torque_constant_nm_per_a * j.motor.gear_ratio) ** 2
            for j in robot.joints]            # P = Σ R_i I_i², I_i = τ_i / (k_t g)   eq. (10)
    readback = robot.applied_torque_readback
    every_step = robot.command_every_step
    start_pos, start_quat = c.getBasePositionAndOrientation(body)
    start_x, start_y = start_pos[0], start_pos[1]
    start_s = terrain.surface_position(start_x)
    start_yaw = c.getEulerFromQuaternion(start_quat)[2]
    start_posture = np.asarray(q0, dtype=float)
    ramp_steps = int(round(spec.ramp_s / dt))
    fall_z, cos_tilt = robot.torso_fall_height_m, math.cos(robot.max_tilt_rad)
    tally = _Tally()
    trace = {"t": [], "x": [], "y": [], "z": [], "roll": [], "pitch": [], "yaw": []} if spec.record else None
    period = max(RENDER_PERIOD_S, spec.duration_s / MAX_FRAMES)
    render_every = max(1, int(round(period / dt))) if frames is not None else 0
    if gif is not None:
        from robots.render import gif_period
        gif_every = max(1, int(round(gif_period(spec.duration_s) / dt)))
    fall_reason, failure, step = "", "", 0
    strides = StrideLog(len(world.foot_ids))
    push_from = int(round(spec.push_at_s / dt))
    push_to = push_from + int(round(PUSH_S / dt)) if spec.push_mps else -1
    push_force = (0.0, world.total_mass * spec.push_mps / PUSH_S, 0.0)   # +y, Δv = push_mps
    settle_steps = int(round(spec.settle_s / dt))
    settle_end = n_steps + 1                      # the step by which a success has settled
    power = 0.0                                   # copper power of the commanded torques
    x, y = start_x, start_y
    while step < n_steps:
        states = c.getJointStates(body, ids)
        if readback and step > 0:
            power = sum(k * s[3] * s[3] for k, s in zip(coef, states))
            tally.energy += power * dt                                  # eq. (11), applied torques
        elif step > 0:
            tally.energy += power * dt                                  # eq. (11), commanded torques
        pos, quat = c.getBasePositionAndOrientation(body)
        x, y, z = pos
        control = step % control_every == 0
        if control:             # fall and stability checks at the control rate (every ≤ 10 ms)
            fall_reason = _instability(c, body, states, pos) or _torso_fall(terrain, pos, quat, fall_z, cos_tilt)
            if not fall_reason:
                contacts = _ground_contacts(world)
                fall_reason = _non_foot_contact(world, contacts)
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
        if spec.stop_at_target and step >= settle_end:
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
            sensors = sense(world, q, quat, contacts)
            strides.update(step * dt, (sensors.left_contact > 0, sensors.right_contact > 0),
                           lambda i: terrain.surface_position(
                               c.getLinkState(body, world.foot_ids[i])[0][0]))
            q_cpg = network.step(control_dt, sensors)
            if step < ramp_steps:      # blend from the initial posture into the CPG's output
                q_cpg = start_posture + (step / ramp_steps) * (q_cpg - start_posture)
            q_target = robot.reflexes(sensors, q_cpg)
            commanded = robot.command(c, body, ids, q_target, q, qd)
            if not readback:
                power = float(np.dot(coef, np.square(commanded)))
        elif every_step:        # the joint-level law between control steps, latest targets
            q, qd = positions_velocities(states)
            commanded = robot.command(c, body, ids, q_target, q, qd)
            if not readback:
                power = float(np.dot(coef, np.square(commanded)))
        if push_from <= step < push_to:     # external forces last one step: re-apply each
            c.applyExternalForce(body, -1, push_force, pos, c.WORLD_FRAME)
        c.stepSimulation()
        step += 1
    else:   # ran the full duration: account the last step, then read the final pose
        if readback:
            power = sum(k * s_[3] * s_[3] for k, s_ in zip(coef, c.getJointStates(body, ids)))
        tally.energy += power * dt
        x, y = c.getBasePositionAndOrientation(body)[0][:2]
    end_quat = c.getBasePositionAndOrientation(body)[1]
    heading = _wrap(c.getEulerFromQuaternion(end_quat)[2] - start_yaw)
    settled = tally.time_to_target is not None and (not failure or step >= settle_end)
    return {"steps": step, "fall_reason": fall_reason, "failure": failure, "tally": tally,
            "settled": settled,
            "distance": terrain.surface_position(x) - start_s, "lateral": y - start_y,
            "heading": heading, "trace": trace, "strides": strides.strides()}


def positions_velocities(states) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and speeds from getJointStates (one array build: cheaper than two fromiter)."""
    both = np.array([s_[:2] for s_ in states])
    return both[:, 0], both[:, 1]


def control_steps(robot: RobotModel) -> int:
    """Physics steps per control step: robot.control_period_s / dt, at least 1."""
    period = robot.control_period_s
    return 1 if period is None else max(1, int(round(period / robot.dt)))


def sense(world: World, q: np.ndarray, quat, contacts: list | None = None):
    """cpg.Sensors from the simulator: joint angles, CoM vs support centre, torso pitch/roll, contacts."""
    from cpg.sensors import Sensors
    links = world.client.getLinkStates(world.body, world.link_ids)   # one query for CoM and feet
    com = centre_of_mass(world, links)
    feet = [links[row][0] for row in world.foot_rows]
    loaded = _loaded_feet(world, _ground_contacts(world) if contacts is None else contacts)
    support = _support_centre(feet, loaded)
    axis_x, axis_y = _torso_up(quat)[:2]
    return Sensors(joint_angles=q, com_x=float(com[0] - support[0]), com_y=float(com[1] - support[1]),
                   torso_pitch=math.asin(max(-1.0, min(1.0, axis_x))),
                   torso_roll=math.asin(max(-1.0, min(1.0, axis_y))),
                   left_contact=float(loaded[0]), right_contact=float(loaded[1]))


def _loaded_feet(world: World, contacts: list) -> tuple:
    return tuple(any(link == f and force > 0 for link, force in contacts) for f in world.foot_ids)


def _torso_up(quat) -> tuple[float, float, float]:
    """The torso's z axis in the world frame (third column of the rotation matrix)."""
    x, y, z, w = quat
    return 2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)


def _instability(c, body, states, pos) -> str:
    total = pos[0] + pos[1] + pos[2]
    for s in states:
        if not -MAX_JOINT_SPEED < s[1] < MAX_JOINT_SPEED:     # also catches NaN
            return "unstable"
        total += s[0]
    if not math.isfinite(total):
        return "unstable"
    vx, vy, vz = c.getBaseVelocity(body)[0]
    if not vx * vx + vy * vy + vz * vz < MAX_BASE_SPEED ** 2:
        return "unstable"
    return ""


def _torso_fall(terrain: Terrain, pos, quat, fall_z: float, cos_tilt: float) -> str:
    if pos[2] - terrain.height(pos[0]) < fall_z:
        return "torso_height"
    if _torso_up(quat)[2] < cos_tilt:
        return "tilt"
    return ""


def _non_foot_contact(world: World, contacts: list) -> str:
    for link, _ in contacts:
        if link not in world.foot_ids:
            return f"contact:{_link_name(world.client, world.body, link)}"
    return ""


def _record(trace: dict, c, t: float, pos, quat) -> None:
    roll, pitch, yaw = c.getEulerFromQuaternion(quat)
    for key, val in zip(trace, (t, pos[0], pos[1], pos[2], roll, pitch, yaw)):
        trace[key].append(float(val))


def _link_name(client, body: int, link: int) -> str:
    return "base" if link < 0 else client.getJointInfo(body, link)[12].decode()


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _result(spec: TrialSpec, robot: RobotModel, terrain: Terrain, out: dict, wall: float,
            cpu: float) -> TrialResult:
    tally, dt, steps = out["tally"], robot.dt, out["steps"]
    reached = tally.time_to_target is not None
    success = out["settled"]   # reached the line and stayed up settle_s after it
    if not success and not out["failure"]:
        out["failure"] = "short"
    fell = out["failure"] in ("fell", "unstable")
    gait = judge(out["strides"], walked_through=out["failure"] in ("", "short"))
    survival = steps * dt
    window = tally.time_to_target if reached else survival
    energy = tally.energy_at_target if reached else tally.energy
    distance = spec.target_m if reached else out["distance"]
    v_a = distance / window if window > 0 else 0.0                    # eq. (12)
    kinetic = 0.5 * robot.mass_kg * v_a ** 2                           # eq. (12)
    efficiency = kinetic / energy if energy > 0 else 0.0               # eq. (13)
    return TrialResult(
        success=bool(success), fell=fell, fall_reason=out["fall_reason"],
        failure_reason="" if success else out["failure"], survival_s=survival,
        distance_m=float(out["distance"]), time_to_target_s=tally.time_to_target,
        speed_mps=float(v_a), lateral_m=float(out["lateral"]), max_lateral_m=float(tally.max_lateral),
        heading_rad=float(out["heading"]), energy_J=float(energy), kinetic_J=float(kinetic),
        efficiency=float(efficiency), robot=spec.robot, terrain=terrain.name, params=spec.params,
        space=spec.space, seed=spec.seed, dt=dt, steps=steps, wall_s=wall, cpu_s=cpu,
        steps_per_s=steps / wall if wall > 0 else 0.0, trace=out["trace"],
        n_strides=gait["n_strides"], stride_times_s=tuple(gait["stride_times_s"]),
        stride_lengths_m=tuple(gait["stride_lengths_m"]), stride_feet=tuple(gait["stride_feet"]),
        stride_end_s=tuple(gait["stride_end_s"]), stride_time_cv=gait["stride_time_cv"],
        stride_length_cv=gait["stride_length_cv"], stride_time_mean_s=gait["stride_time_mean_s"],
        stride_length_mean_m=gait["stride_length_mean_m"], steady=gait["steady"])
