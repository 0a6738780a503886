"""How cost grows: the QARL decision phase, the SOM update and PyBullet stepping against joints.

Decision throughput times the screening path of ``hybrid.optimizers.qarl`` (``SuccessFailureLearner``):
d_f - d_s against the success and the failure map (eqs. (1)-(2)) and the go/no-go comparison
with the vigilance (eq. (3)), on M uniform candidates, with and without drawing the candidates.

Steps/s against joints: a fixed-base chain of N revolute links (capsules, alternating pitch and
roll axes, each joint held by a velocity motor set once, no ground, no self-collision), under the
trial's solver settings (gravity, dt, PyBullet's defaults otherwise). It measures the articulated
-body and motor-constraint cost per joint without contacts; the robots' own bare stepping rates
(with their contacts) are listed beside it.
"""

from __future__ import annotations

import time

import numpy as np

import hybrid
from robots.world import bullet_client
from som import SOM
from studies.bench.config import SpeedConfig
from studies.bench.speed import WARMUP_STEPS

CHAIN_LINK_LENGTH_M = 0.12
CHAIN_LINK_MASS_KG = 0.3
CHAIN_MOTOR_FORCE_NM = 50.0


def _times(fn, repeats: int) -> list[float]:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return times


def _median_time(fn, repeats: int) -> float:
    return float(np.median(_times(fn, repeats)))


def decision_throughput(side: int, dim: int, candidates: int, repeats: int, seed: int) -> dict:
    """Candidates/s screened against two side^3-neuron maps in [0, 1]^dim."""
    opt = hybrid.make("qarl", bounds=[(0.0, 1.0)] * dim, seed=seed, map_shape=(side,) * 3)
    rng = np.random.default_rng(seed)
    block = rng.random((candidates, dim))

    def screen_only():
        return opt.go(block)  # eqs. (1)-(3)

    def draw_and_screen():
        return opt.go(rng.random((candidates, dim)))

    screen_times = _times(screen_only, repeats)
    t_screen = float(np.median(screen_times))
    t_draw = _median_time(draw_and_screen, repeats)
    return {
        "neurons": side**3,
        "dim": dim,
        "candidates": candidates,
        "candidates_per_s": candidates / t_screen,
        "candidates_per_s_spread": [candidates / max(screen_times), candidates / min(screen_times)],
        "candidates_per_s_with_sampling": candidates / t_draw,
        "ns_per_candidate": 1e9 * t_screen / candidates,
    }


def som_update_us(side: int, dim: int, updates: int, seed: int) -> float:
    """Wall time of one ``SOM.update`` (eq. (4)) of a side^3 map, in µs."""
    som = SOM((side,) * 3, dim, seed=seed)
    vectors = np.random.default_rng(seed).random((updates, dim))
    som.update(vectors[0], 1.0)
    start = time.perf_counter()
    for v in vectors:
        som.update(v, 1.0)
    return 1e6 * (time.perf_counter() - start) / updates


def chain_steps_per_s(links: int, steps: int, dt: float) -> float:
    c = bullet_client()
    try:
        c.setGravity(0, 0, -9.81)
        c.setTimeStep(dt)
        shape = c.createCollisionShape(
            c.GEOM_CAPSULE, radius=0.02, height=CHAIN_LINK_LENGTH_M - 0.04
        )
        down = [0.0, 0.0, -CHAIN_LINK_LENGTH_M]
        body = c.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=shape,
            basePosition=[0.0, 0.0, CHAIN_LINK_LENGTH_M * (links + 1)],
            linkMasses=[CHAIN_LINK_MASS_KG] * links,
            linkCollisionShapeIndices=[shape] * links,
            linkVisualShapeIndices=[-1] * links,
            linkPositions=[down] * links,
            linkOrientations=[[0, 0, 0, 1]] * links,
            linkInertialFramePositions=[[0, 0, 0]] * links,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * links,
            linkParentIndices=list(range(links)),
            linkJointTypes=[c.JOINT_REVOLUTE] * links,
            linkJointAxis=[[0, 1, 0] if i % 2 == 0 else [1, 0, 0] for i in range(links)],
        )
        ids = list(range(links))
        for i in ids:
            c.resetJointState(body, i, 0.1 * (-1) ** i)
        c.setJointMotorControlArray(
            body,
            ids,
            c.VELOCITY_CONTROL,
            targetVelocities=[0.0] * links,
            forces=[CHAIN_MOTOR_FORCE_NM] * links,
        )
        for _ in range(WARMUP_STEPS):
            c.stepSimulation()
        start = time.perf_counter()
        for _ in range(steps):
            c.stepSimulation()
        return steps / (time.perf_counter() - start)
    finally:
        c.disconnect()


def scaling_benchmarks(config: SpeedConfig, chain_dt: float) -> dict:
    """Decision cost against map size (dim 3) and dimension (125 neurons), SOM update cost,
    and steps/s of the revolute chains."""
    r, seed, m = config.decision_repeats, config.seed, config.scaling_candidates
    reference = decision_throughput(5, 3, config.decision_candidates, r, seed)
    by_size = [decision_throughput(side, 3, m, r, seed) for side in config.map_sides]
    by_dim = [decision_throughput(5, dim, m, r, seed) for dim in config.decision_dims]
    som_rows = [
        {
            "neurons": side**3,
            "dim": 3,
            "us_per_update": som_update_us(side, 3, config.som_updates, seed),
        }
        for side in config.map_sides
    ]
    chains = [
        {
            "joints": n,
            "dt": chain_dt,
            "steps_per_s": chain_steps_per_s(n, config.chain_steps, chain_dt),
        }
        for n in config.chain_links
    ]
    return {
        "decision_reference": reference,
        "decision_by_map_size": by_size,
        "decision_by_dim": by_dim,
        "som_update": som_rows,
        "som_update_us_125": som_update_us(5, 3, config.som_updates, seed),
        "chain_steps_per_s": chains,
    }
