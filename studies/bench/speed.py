"""Per-robot runtime: bare stepping, the full trial, the CPG, and the runner's parallel efficiency.

Bare stepping builds the world the trial builds (``robots.world.build_world``: same robot,
terrain, dt and self-collision) and steps it with the joints held at the stance by the cheaper of
two hold modes, both measured:

* ``motors``: velocity motors at zero speed bounded by each joint's effort, set once (PyBullet
  keeps motor commands; the solver carries one motor constraint per joint, as under the NAO's
  velocity-servo law);
* ``per_step``: the robot's own ``command`` towards the stance, sent every step after reading the
  joint states (what a torque-controlled robot needs: a TORQUE_CONTROL command lasts one step).

The full-trial rate is steps / wall of ``robots.run_trial``'s simulation loop (sensing, CPG,
reflexes, commands, fall checks, energy and the trace log included; ``TrialResult.wall_s``) on
the longest-surviving of a few seeded gait draws, with ``stop_at_target=False`` and a target and
lane that cannot end it. Like bare stepping it excludes building the world, so the ratio compares
like with like; the end-to-end rate (steps / wall of the whole ``run_trial`` call, client and
world building included) and the set-up time per trial are reported beside it. Bare stepping and
the trial are measured in interleaved rounds in this process. Each judged figure is measured
``SpeedConfig.repeats`` times (default 3): its median is judged, its spread (min-max) printed.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

import hybrid
from hybrid.runner import RunConfig, run
from robots.registry import make_robot, task_defaults
from robots.sensing import positions_velocities
from robots.spec import SPACE_DIMS, TrialSpec
from robots.terrain import make_terrain
from robots.trial import cpg_for, run_trial
from robots.world import build_world, bullet_client
from studies.bench.config import SpeedConfig
from studies.lib.trials import RobotTrial

HOLD_MODES = ("motors", "per_step")
WARMUP_STEPS = 50
UNBOUNDED_M = 1000.0  # target and lane (m) that no benchmark trial reaches
PARALLEL_JITTER = 1e-4  # half-width of the box around the gait the parallel trials draw from


def space_of(robot: str) -> str:
    return task_defaults(robot).space


def long_spec(robot: str, params, duration_s: float, **changes) -> TrialSpec:
    """A trial that only a fall or the duration ends."""
    return TrialSpec(
        robot=robot,
        space=space_of(robot),
        params=tuple(float(p) for p in params),
        duration_s=duration_s,
        target_m=UNBOUNDED_M,
        lane_m=UNBOUNDED_M,
        stop_at_target=False,
        startup_ramp_s=min(1.0, duration_s),
        **changes,
    )


# ----- the gait ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Gait:
    params: tuple[float, ...]
    survival_s: float  # in the probe of probe_duration_s
    draws: int


def pick_gait(robot: str, config: SpeedConfig) -> Gait:
    """The longest-surviving of ``gait_draws`` seeded uniform draws (ties: the first)."""
    rng = np.random.default_rng([config.seed, sum(map(ord, robot))])
    best: Gait | None = None
    for _ in range(config.gait_draws):
        params = tuple(float(v) for v in rng.random(SPACE_DIMS[space_of(robot)]))
        res = run_trial(long_spec(robot, params, config.probe_duration_s))
        if best is None or res.survival_s > best.survival_s:
            best = Gait(params, res.survival_s, config.gait_draws)
    return best


# ----- bare stepping -------------------------------------------------------------------------
def bare_steps_per_s(robot_name: str, steps: int, hold: str) -> float:
    """Steps/s of the trial's world with the joints held at the stance (see the module doc)."""
    if hold not in HOLD_MODES:
        raise ValueError(f"hold={hold!r}: expected one of {list(HOLD_MODES)}")
    robot = make_robot(robot_name)
    stance = robot.stance_vector()
    client = bullet_client()
    try:
        world = build_world(client, robot, make_terrain("flat"), None, stance)
        step = _hold_step(world, stance, hold)
        for _ in range(WARMUP_STEPS):
            step()
        start = time.perf_counter()
        for _ in range(steps):
            step()
        return steps / (time.perf_counter() - start)
    finally:
        client.disconnect()


def _hold_step(world, stance: np.ndarray, hold: str):
    c, body, ids, robot = world.client, world.body, world.joint_ids, world.robot
    if hold == "motors":
        c.setJointMotorControlArray(
            body,
            ids,
            c.VELOCITY_CONTROL,
            targetVelocities=[0.0] * len(ids),
            forces=[j.effort for j in robot.joints],
        )
        return c.stepSimulation

    def step():
        q, qd = positions_velocities(c.getJointStates(body, ids))  # as the trial reads them
        robot.command(c, body, ids, stance, q, qd)
        c.stepSimulation()

    return step


# ----- the full trial ------------------------------------------------------------------------
def trial_rates(robot: str, gait: Gait, config: SpeedConfig) -> dict:
    """Repeat the trial until trial_min_steps steps: end-to-end and loop-only steps/s."""
    spec = long_spec(robot, gait.params, config.trial_duration_s, record=True)
    steps, wall, loop_wall, trials = 0, 0.0, 0.0, 0
    while steps < config.trial_min_steps:
        start = time.perf_counter()
        res = run_trial(spec)
        wall += time.perf_counter() - start
        steps, loop_wall, trials = steps + res.steps, loop_wall + res.wall_s, trials + 1
    return {
        "steps": steps,
        "trials": trials,
        "steps_per_trial": steps / trials,
        "steps_per_s": steps / loop_wall,
        "end_to_end_steps_per_s": steps / wall,
        "setup_s_per_trial": (wall - loop_wall) / trials,
    }


def _sensors(robot):
    from cpg.sensors import Sensors

    return Sensors(
        joint_angles=robot.stance_vector(),
        com_x=0.01,
        com_y=-0.005,
        torso_pitch=0.03,
        torso_roll=0.01,
        left_contact=1.0,
        right_contact=0.0,
    )


def _us_per_call(fn, calls: int) -> float:
    for _ in range(WARMUP_STEPS):
        fn()
    start = time.perf_counter()
    for _ in range(calls):
        fn()
    return 1e6 * (time.perf_counter() - start) / calls


def cpg_us_per_step(robot_name: str, params, steps: int) -> float:
    """Wall time of one ``CPGNetwork.step`` with every sensor field supplied, in µs."""
    robot = make_robot(robot_name)
    network = cpg_for(tuple(params), space_of(robot_name), robot)
    sensors = _sensors(robot)
    return _us_per_call(lambda: network.step(robot.dt, sensors), steps)


def reflexes_us_per_step(robot_name: str, steps: int) -> float:
    """Wall time of the robot-side feedback ``RobotModel.reflexes`` on the CPG output, in µs."""
    robot = make_robot(robot_name)
    sensors, target = _sensors(robot), robot.stance_vector()
    return _us_per_call(lambda: robot.reflexes(sensors, target), steps)


def simulation_rates(robot: str, config: SpeedConfig) -> dict:
    """Gait choice, then interleaved rounds of (bare stepping in both hold modes, full trial)."""
    gait = pick_gait(robot, config)
    rounds = []
    for _ in range(config.repeats):
        bare = {h: bare_steps_per_s(robot, config.physics_steps, h) for h in HOLD_MODES}
        trial = trial_rates(robot, gait, config)
        physics = max(bare.values())
        rounds.append(
            {
                "bare": bare,
                "physics": physics,
                "trial": trial,
                "ratio": trial["steps_per_s"] / physics,
            }
        )
    dt = make_robot(robot).dt

    def med(f):
        return float(np.median([f(r) for r in rounds]))

    hold = {h: med(lambda r, h=h: r["bare"][h]) for h in HOLD_MODES}
    physics, trial = max(hold.values()), med(lambda r: r["trial"]["steps_per_s"])
    return {
        "dt": dt,
        "gait": list(gait.params),
        "gait_probe_survival_s": gait.survival_s,
        "gait_draws": gait.draws,
        "repeats": config.repeats,
        "physics_steps_per_s": physics,
        "physics_hold": hold,
        "trial_steps_per_s": trial,
        "trial_end_to_end_steps_per_s": med(lambda r: r["trial"]["end_to_end_steps_per_s"]),
        "trial_setup_s": med(lambda r: r["trial"]["setup_s_per_trial"]),
        "trial_steps_per_trial": med(lambda r: r["trial"]["steps_per_trial"]),
        "trial_vs_physics": med(lambda r: r["ratio"]),
        "trial_vs_physics_spread": spread([r["ratio"] for r in rounds]),
        "real_time_factor_per_core": trial * dt,
        "physics_real_time_factor": physics * dt,
        # what a trial step costs beyond a bare step (sensing, CPG, reflexes, commands, checks)
        "trial_overhead_us_per_step": 1e6 / trial - 1e6 / physics,
        "cpg_us_per_step": cpg_us_per_step(robot, gait.params, config.cpg_steps),
        "reflexes_us_per_step": reflexes_us_per_step(robot, config.cpg_steps),
    }


# ----- parallel efficiency -------------------------------------------------------------------
def parallel_efficiency(
    robot: str,
    gait: tuple[float, ...],
    loop_steps_per_s: float,
    survival_s: float,
    config: SpeedConfig,
) -> dict:
    """The runner on the same real trials, one core against all cores.

    rate(1): ``hybrid.runner.run`` with n_jobs=1 on the "sequential" backend (in this process:
    the serial throughput without inter-process costs; loky's n_jobs=1 would start a fresh worker
    process per run). rate(all): n_jobs=cores on "loky", after a warm-up run so the reusable
    worker pool is started and has imported pybullet. efficiency = rate(all) / (cores rate(1)).
    The trials are the benchmark gait jittered by +-1e-4, each sized to about
    ``parallel_trial_wall_s`` of wall time (shorter if the gait falls earlier).
    """
    cores = os.cpu_count() or 1
    dt = make_robot(robot).dt
    duration = max(10 * dt, min(config.parallel_trial_wall_s * loop_steps_per_s * dt, survival_s))
    trial = RobotTrial(spec=long_spec(robot, gait, duration), quality="speed")
    bounds = [(max(0.0, p - PARALLEL_JITTER), min(1.0, p + PARALLEL_JITTER)) for p in gait]
    n, batch = config.parallel_trials, 2 * cores
    _timed_run(trial, bounds, batch, cores, "loky", batch, config.seed)  # warm the pool
    serial, parallel = [], []
    for _ in range(config.repeats):
        serial.append(n / _timed_run(trial, bounds, n, 1, "sequential", batch, config.seed))
        parallel.append(n / _timed_run(trial, bounds, n, cores, "loky", batch, config.seed))
    efficiency = [p / (cores * s) for s, p in zip(serial, parallel)]
    return {
        "cores": cores,
        "trial_duration_s": duration,
        "trials": n,
        "batch_size": batch,
        "repeats": config.repeats,
        "trials_per_s_1": float(np.median(serial)),
        "trials_per_s_all": float(np.median(parallel)),
        "speedup": float(np.median([p / s for s, p in zip(serial, parallel)])),
        "efficiency": float(np.median(efficiency)),
        "efficiency_spread": spread(efficiency),
    }


def spread(values) -> list[float]:
    """[min, max] of a figure's repeats."""
    return [float(min(values)), float(max(values))]


def _timed_run(trial, bounds, budget: int, jobs: int, backend: str, batch: int, seed: int) -> float:
    config = RunConfig(
        budget=budget,
        batch_size=batch,
        n_jobs=jobs,
        seed=seed,
        out_dir=None,
        timeout_s=None,
        backend=backend,
    )
    start = time.perf_counter()
    run(hybrid.make("random", bounds=bounds, seed=seed), trial, config, progress=False)
    return time.perf_counter() - start


def robot_benchmarks(robot: str, config: SpeedConfig) -> dict:
    sim = simulation_rates(robot, config)
    sim["parallel"] = parallel_efficiency(
        robot, tuple(sim["gait"]), sim["trial_steps_per_s"], sim["gait_probe_survival_s"], config
    )
    sim["parallel_efficiency"] = sim["parallel"]["efficiency"]
    return sim
