"""``qarl``: the paper's success-failure learning with adaptive reward (Sec. II, Fig. 5).

A random vector v from Omega = [0, 1]^dim is evaluated against the success and the failure map
(eqs. (1)-(2): d_s, d_f = distance to the winner neuron) and decided by eq. (3): "go" when
d_f - d_s > s_vig, else "no-go" (the early-warning signal) and another vector is drawn. Only "go"
vectors become trials. A success is learnt by the success map with the adaptive reward rho of
eqs. (4)-(6) (rho = 1 when ``adaptive_reward=False``); a failure is learnt by the failure map.

Departures from the strictly sequential loop of the paper, all documented choices:

* Batches. ``ask(n)`` screens uniform candidates in vectorised blocks (64 n, doubling up to
  ``candidate_block``) and keeps the first n "go" vectors in order. The maps learn only in
  ``tell``, so within one batch the maps are fixed; ``ask(1)``/``tell`` alternation is exactly
  the paper's loop.
  Unused candidates of a block are discarded (they are fresh uniform draws, so nothing is biased).
* Vigilance. Algorithm 1 (step 0.01, s_vig kept in [-D, D], D = sqrt(dim) the diagonal of the unit
  box) is applied once per told trial when ``adaptive_vigilance``. The saturation rule (after
  ``max_rejections`` consecutive no-go decisions, s_vig -= step) runs in both modes: with a fixed
  vigilance that can reject everything no trial could otherwise ever be asked.
* First trial. The maps are initialised uniformly in Omega (the paper: "maps will be initialized
  in the state space"), so before any experience d_f - d_s is random and the first trial is a
  uniform vector with d_f - d_s > s_vig (initial s_vig = ``vigilance``, default 0).
* Failure map reward. ``failure_reward="constant"`` (the paper: the failure map learns every
  failure alike, rho = 1) or ``"adaptive"`` (the Atlas report, Sec. 2.3.2 / 3.5.2.2: eq. (5)
  applied to the failure's reward, i.e. its survival time).
* Recommendation. ``recommendation="best"`` is Sec. II-F (the success-map neuron closest to the
  trial with the maximal reward). Two options not in the seeds return a told success inside the
  success region instead, for a point that survives perturbations: ``"medoid"``, the most
  central success (the smallest summed unit-box distance to all other successes), and
  ``"deepest"``, the success farthest from every told failure, among the successes with another
  success closer to them than that failure (an isolated lucky success is not a region), ties to the
  higher reward. ``"deepest"`` falls back to ``"best"`` without any failure. Both keep the told
  points in the learner (and its state). How often each survives the perturbation set on the
  flagship is measured in docs/measurements.md ("Long walks and robustness"). ``recommendations(k)``
  gives up to k candidates for a caller that tests them before trusting one (the flagship's
  ``--validate``): for ``"medoid"`` the medoid, then alternately the deepest successes and the
  most central success of each other part of a k-means partition of the successes; for
  ``"deepest"`` the k deepest successes; for ``"best"`` the Sec. II-F neuron alone.
* Sampling. ``sampling="uniform"`` is the paper. ``"near_success"`` (an improvement for higher
  dimensions, not in the seeds) draws a share ``near_success_share`` of the candidates from a
  Gaussian of width ``near_success_sigma`` around success-map neurons once a success exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import zip_longest
from typing import Mapping

import numpy as np

import checks
from som import SOM, AdaptiveReward, SOMConfig

from ..base import Optimizer, Outcome, rng_from_state, rng_state
from ..declaration import option
from ..presets import check_preset
from ..registry import register

FAILURE_REWARDS = ("constant", "adaptive")
SAMPLINGS = ("uniform", "near_success")
SUCCESS_MAP_INITS = ("omega", "first_success")
EXPLORES = ("maps", "best_failures")
KEPT_FAILURES = 8  # the best failures kept for explore="best_failures"
# preset="paper": the paper's QARL (Fig. 5) for the options whose defaults here depart from it.
PAPER_PRESET = {"sampling": "uniform", "explore": "maps", "success_map_init": "omega"}
RECOMMENDATIONS = ("best", "medoid", "deepest")
PAIRWISE_ROWS = 256  # rows per block of the recommendations' pairwise distances (bounded memory)
DECAYS = ("inverse", "exponential", "linear")
FIRST_BLOCK = 64  # candidates per asked point in an ask's first screening block; then doubling


def default_map_shape(dim: int) -> tuple[int, ...]:
    """The paper's 5 x 5 x 5 map (Sec. IV-B); a 5 x 5 map in 2-D."""
    return (5,) * min(dim, 3)


@dataclass(frozen=True)
class QARLConfig:
    """The options of ``qarl`` (and of the hybrid's QARL side); validated on construction.

    The defaults are the ``qarl`` optimizer's; ``preset="paper"`` gives the paper's choices
    (``PAPER_PRESET``) for the options left at them.
    """

    preset: str = option(
        "default",
        '"paper": the paper\'s choices for every option left at '
        'its default (PAPER_PRESET); "default": none',
    )
    map_shape: tuple[int, ...] | None = option(
        None, "the neuron grid of both maps; None: 5 x 5 x 5 (5 x 5 in 2-D)"
    )
    vigilance: float = option(0.0, "initial s_vig of eq. (3), in [-sqrt(dim), sqrt(dim)]")
    adaptive_vigilance: bool = option(True, "adapt s_vig after every told trial (Algorithm 1)")
    vigilance_step: float = option(0.01, "Algorithm 1's step of s_vig, in (0, 1]")
    max_rejections: int = option(
        1000,
        "consecutive no-go decisions after which s_vig falls by "
        "one step (the saturation rule, Sec. IV-C)",
    )
    adaptive_reward: bool = option(
        True,
        "the success map learns with the adaptive reward rho of eq. (5) (QARL); False: rho = 1",
    )
    rho_min: float = option(0.1, "the adaptive reward's lower bound (Sec. IV-B)")
    rho_max: float = option(2.5, "the adaptive reward's upper bound (Sec. IV-B)")
    failure_reward: str = option(
        "constant",
        '"constant": the failure map learns every failure '
        'alike (rho = 1); "adaptive": eq. (5) on its reward',
    )
    sampling: str = option(
        "near_success",
        '"uniform" candidates (the paper) or "near_success": a share around success neurons',
    )
    near_success_share: float = option(
        0.5,
        "share of candidates drawn near success neurons "
        "(or near the best failures while exploring)",
    )
    near_success_sigma: float = option(0.05, "width of the near-success Gaussian, unit box")
    explore: str = option(
        "best_failures",
        'before the first success: "maps" (eq. (3) on the '
        'maps) or "best_failures" (around the best failures)',
    )
    explore_sigma: float = option(0.1, "width of the Gaussian around the best failures")
    target_success_ratio: float = option(1.0, "Algorithm 1's N_s / N_f aimed at (the paper: 1)")
    candidate_block: int = option(4096, "the most candidates screened at once")
    success_map_init: str = option(
        "first_success",
        '"omega": both maps start uniform in Omega '
        '(the paper); "first_success": the success '
        "map moves to the first success",
    )
    first_success_spread: float = option(
        0.02, "spread of the success neurons around the first success"
    )
    som_learning_rate: float = option(0.5, "gamma(0) of eq. (4), in (0, 1]")
    som_decay_steps: float = option(100.0, "the learning rate's decay time, in updates")
    som_decay: str = option(
        "inverse", 'the learning rate\'s decay: "inverse", "exponential" or "linear"'
    )
    som_radius: float | None = option(
        None, "neighbourhood radius; None: half the largest grid side"
    )
    recommendation: str = option(
        "best", '"best" (Sec. II-F), "medoid" or "deepest" (a told success inside the region)'
    )

    def __post_init__(self):
        if self.map_shape is not None:
            shape = tuple(self.map_shape)
            if not shape or any(
                not checks.is_number(s) or not isinstance(s, int) or s < 1 for s in shape
            ):
                raise ValueError(
                    f"map_shape={self.map_shape!r}: expected a non-empty tuple of positive ints"
                )
            object.__setattr__(self, "map_shape", shape)
        check_preset(self.preset)
        checks.number("vigilance", self.vigilance)
        checks.flag("adaptive_vigilance", self.adaptive_vigilance)
        checks.flag("adaptive_reward", self.adaptive_reward)
        checks.number("vigilance_step", self.vigilance_step, 0.0, 1.0, low_open=True)
        checks.integer("max_rejections", self.max_rejections, 1)
        checks.number("rho_min", self.rho_min, 0.0)
        checks.number("rho_max", self.rho_max, 0.0)
        if self.rho_min >= self.rho_max:
            raise ValueError(f"rho_min={self.rho_min!r} must be < rho_max={self.rho_max!r}")
        checks.choice("failure_reward", self.failure_reward, FAILURE_REWARDS)
        checks.choice("sampling", self.sampling, SAMPLINGS)
        checks.number("near_success_share", self.near_success_share, 0.0, 1.0)
        checks.number("near_success_sigma", self.near_success_sigma, 0.0, 1.0, low_open=True)
        checks.choice("explore", self.explore, EXPLORES)
        checks.number("explore_sigma", self.explore_sigma, 0.0, 1.0, low_open=True)
        checks.number("target_success_ratio", self.target_success_ratio, 0.0, low_open=True)
        checks.integer("candidate_block", self.candidate_block, 1)
        checks.choice("success_map_init", self.success_map_init, SUCCESS_MAP_INITS)
        checks.choice("recommendation", self.recommendation, RECOMMENDATIONS)
        checks.number("first_success_spread", self.first_success_spread, 0.0, 1.0)
        checks.number("som_learning_rate", self.som_learning_rate, 0.0, 1.0, low_open=True)
        checks.number("som_decay_steps", self.som_decay_steps, 0.0, low_open=True)
        checks.choice("som_decay", self.som_decay, DECAYS)
        if self.som_radius is not None:
            checks.number("som_radius", self.som_radius, 0.0, low_open=True)

    def som_config(self) -> SOMConfig:
        radius_final = 0.5 if self.som_radius is None else min(0.5, self.som_radius)
        return SOMConfig(
            learning_rate=self.som_learning_rate,
            decay=self.som_decay,
            decay_steps=self.som_decay_steps,
            radius=self.som_radius,
            radius_final=radius_final,
        )


class SuccessFailureLearner:
    """The two maps, the adaptive rewards, the vigilance and the go/no-go screening (unit box).

    Shared by ``qarl`` and by the QARL side of ``hybrid``.
    """

    def __init__(self, dim: int, rng: np.random.Generator, config: QARLConfig):
        self.dim, self.rng, self.config = dim, rng, config
        self.diagonal = math.sqrt(dim)  # D of Algorithm 1
        if abs(config.vigilance) > self.diagonal:
            raise ValueError(
                f"vigilance={config.vigilance!r}: expected s_vig in [-D, D] = "
                f"[{-self.diagonal:.4g}, {self.diagonal:.4g}] for dim={dim}"
            )
        shape = config.map_shape or default_map_shape(dim)
        map_seeds = rng.integers(0, 2**31, size=2)
        self.success_map = SOM(shape, dim, seed=int(map_seeds[0]), config=config.som_config())
        self.failure_map = SOM(shape, dim, seed=int(map_seeds[1]), config=config.som_config())
        self.success_reward = AdaptiveReward(config.rho_min, config.rho_max)
        self.failure_reward = AdaptiveReward(config.rho_min, config.rho_max)
        self.vigilance = float(config.vigilance)
        self.n_success = 0
        self.n_failure = 0
        self.rejections = 0  # consecutive no-go decisions (saturation rule)
        self.saturations = 0
        self.best_unit: np.ndarray | None = None  # the success with the maximal reward
        self.best_reward = -math.inf
        self.best_failures: list[tuple[float, np.ndarray]] = []  # (reward, unit), best first
        self.told: list = []  # [unit point, success, reward] of every trial (not for "best")

    # ----- evaluation and decision, eqs. (1)-(3) --------------------------------------------
    def margin(self, V: np.ndarray) -> np.ndarray:
        """d_f - d_s for each row of V (eqs. (1)-(2)).

        With ``success_map_init="first_success"`` the success map holds nothing before the first
        success (its neurons are placed there), so until then d_s = 0: the decision is d_f > s_vig,
        keep away from the failures -- a space-filling search instead of one drawn to the
        untrained neurons' random places."""
        d_f = self.failure_map.distance(V)
        if self.n_success == 0 and self.config.success_map_init == "first_success":
            return d_f
        return d_f - self.success_map.distance(V)

    def screen(self, n: int) -> np.ndarray:
        """The next n "go" vectors of eq. (3), screening candidates a block at a time."""
        if self._exploring():
            return self._explore(n)
        accepted: list[np.ndarray] = []
        block = min(self.config.candidate_block, FIRST_BLOCK * n)
        while len(accepted) < n:
            candidates = self._candidates(block)
            margins = self.margin(candidates)
            self._accept_from(candidates, margins, accepted, n)
            block = min(self.config.candidate_block, 2 * block)  # many rejections: screen more
        return np.array(accepted)

    def _accept_from(self, candidates, margins, accepted, n) -> None:
        pos, block = 0, candidates.shape[0]
        while pos < block and len(accepted) < n:
            limit = min(block, pos + self.config.max_rejections - self.rejections)
            go = np.flatnonzero(margins[pos:limit] > self.vigilance)  # eq. (3): EWS = 0
            if go.size:
                j = pos + int(go[0])
                accepted.append(candidates[j])
                self.rejections = 0
                pos = j + 1
                continue
            self.rejections += limit - pos
            pos = limit
            if self.rejections >= self.config.max_rejections:
                self._saturate()

    def _saturate(self) -> None:
        """Sec. IV-C: every vector rejected max_rejections times in a row: s_vig -= step."""
        self.vigilance = max(-self.diagonal, self.vigilance - self.config.vigilance_step)
        self.rejections = 0
        self.saturations += 1

    def _exploring(self) -> bool:
        return self.config.explore == "best_failures" and self.n_success == 0

    def _explore(self, n: int) -> np.ndarray:
        """explore="best_failures", before any success: no map can warn yet, so every vector
        goes; a share near_success_share is drawn around the best failures (by reward, i.e.
        survival: the ones that came nearest to succeeding), the rest uniformly."""
        points = self.rng.random((n, self.dim))
        if self.best_failures:
            near = self.rng.random(n) < self.config.near_success_share
            picks = self.rng.integers(0, len(self.best_failures), size=n)
            centres = np.array([self.best_failures[i][1] for i in picks])
            jitter = self.config.explore_sigma * self.rng.standard_normal((n, self.dim))
            points = np.where(near[:, None], np.clip(centres + jitter, 0.0, 1.0), points)
        return points

    def _candidates(self, block: int) -> np.ndarray:
        uniform = self.rng.random((block, self.dim))
        if self.config.sampling == "uniform" or self.n_success == 0:
            return uniform
        n_near = int(round(self.config.near_success_share * block))
        centres = self.success_map.weights[
            self.rng.integers(0, self.success_map.n_neurons, size=n_near)
        ]
        near = centres + self.config.near_success_sigma * self.rng.standard_normal(centres.shape)
        uniform[:n_near] = np.clip(near, 0.0, 1.0)
        return uniform[self.rng.permutation(block)]

    # ----- learning, eqs. (4)-(6), and Algorithm 1 -----------------------------------------
    def learn(self, U: np.ndarray, outcomes: list[Outcome], adapt_vigilance: bool) -> None:
        for u, outcome in zip(U, outcomes):
            if self.config.recommendation != "best":
                self.told.append(
                    [
                        np.asarray(u, dtype=float).tolist(),
                        bool(outcome.success),
                        float(outcome.reward),
                    ]
                )
            if outcome.success:
                self._learn_success(u, outcome.reward)
            else:
                self._learn_failure(u, outcome.reward)
            if adapt_vigilance:
                self.adapt_vigilance()

    def _learn_success(self, u: np.ndarray, reward: float) -> None:
        if self.n_success == 0 and self.config.success_map_init == "first_success":
            self.restart_success_map_at(u)
        rho = self.success_reward(reward) if self.config.adaptive_reward else 1.0  # eqs. (5)-(6)
        self.success_map.update(u, rho)  # eq. (4)
        self.n_success += 1
        if reward > self.best_reward:
            self.best_unit, self.best_reward = u.copy(), reward

    def forget_best(self) -> None:
        """No best success (the hybrid, when it takes a handoff to an isolated success back):
        the next success told is the best until a better one."""
        self.best_unit, self.best_reward = None, -math.inf

    def restart_success_map_at(self, u: np.ndarray) -> None:
        """Move every success neuron next to u (option "first_success": the first success;
        the hybrid: a newly opened success region)."""
        state = self.success_map.state_dict()
        jitter = self.config.first_success_spread * self.rng.standard_normal(
            (self.success_map.n_neurons, self.dim)
        )
        state["weights"] = np.clip(u + jitter, 0.0, 1.0)
        self.success_map = SOM.from_state_dict(state)

    def _learn_failure(self, u: np.ndarray, reward: float) -> None:
        adaptive = self.config.failure_reward == "adaptive"
        rho = self.failure_reward(reward) if adaptive else 1.0
        self.failure_map.update(u, rho)  # eq. (4)
        self.n_failure += 1
        self.best_failures.append((float(reward), u.copy()))
        self.best_failures.sort(key=lambda item: -item[0])
        del self.best_failures[KEPT_FAILURES:]

    def adapt_vigilance(self) -> None:
        """Algorithm 1: take risks when N_s > N_f, avoid them when N_s < N_f."""
        step = self.config.vigilance_step
        target = self.config.target_success_ratio * self.n_failure
        if self.n_success > target:
            self.vigilance = max(-self.diagonal, self.vigilance - step)
        elif self.n_success < target:
            self.vigilance = min(self.diagonal, self.vigilance + step)

    def recommend_unit(self) -> np.ndarray | None:
        """Sec. II-F: the success-map neuron closest to the trial with the maximal reward;
        "medoid" / "deepest": a told success inside the region (module docstring)."""
        units = self.recommend_units(1)
        return units[0].copy() if len(units) else None

    def recommend_units(self, k: int) -> np.ndarray:
        """Up to k candidate recommendations (unit rows), the rule's choice first: "medoid"
        the most central told success, then the deepest successes and the most central ones of
        the parts of the successes in turn (``medoid_and_deepest``), "deepest" the told
        successes by clearance from the told
        failures (the supported ones first); "best" the Sec. II-F neuron alone (and
        "deepest" without any failure)."""
        if self.best_unit is None:
            return np.empty((0, self.dim))
        if self.config.recommendation == "medoid":
            return self.medoid_and_deepest(k)
        if self.config.recommendation == "deepest":
            deepest = self.deepest_successes(k)
            if len(deepest):
                return deepest
        return self.success_map.weights[[self.success_map.winner(self.best_unit)]].copy()

    def _told_points(self):
        points = np.array([t[0] for t in self.told], dtype=float).reshape(-1, self.dim)
        success = np.array([t[1] for t in self.told], dtype=bool)
        reward = np.array([t[2] for t in self.told], dtype=float)
        return points[success], points[~success], reward[success]

    def medoid_successes(self, k: int) -> np.ndarray:
        """The most central told success (smallest summed distance to the other successes),
        then, of a k-means partition of the successes into k parts, the most central success
        of each part but the one holding that first candidate, the largest part first: up to
        k candidates spread over the region."""
        S, _, _ = self._told_points()
        if len(S) == 0:
            return S
        first = _medoid(S)
        if k == 1 or len(S) == 1:
            return first[None]
        from scipy.cluster.vq import kmeans2  # here: workers never need it

        parts = min(k, len(S))
        # a fixed stream: asking for candidates never moves the learner's own RNG
        _, labels = kmeans2(S, parts, minit="++", seed=np.random.default_rng(0))
        own = labels[int(np.flatnonzero(np.all(S == first, axis=1))[0])]
        groups = [np.flatnonzero(labels == c) for c in range(parts) if c != own]
        groups = sorted((g for g in groups if len(g)), key=len, reverse=True)
        return np.array([first, *(_medoid(S[g]) for g in groups)])

    def medoid_and_deepest(self, k: int) -> np.ndarray:
        """Up to k candidates, alternately from ``medoid_successes`` (the region's centre and
        its parts) and ``deepest_successes``, the medoid first, each point once. The two rules
        fail in different seeds: the successes gather where the optimizer sampled, often near
        the fast boundary, so the medoid can sit close to the falls, while the deepest success
        keeps its clearance from them but can be slow or alone (docs/measurements.md)."""
        half = (k + 1) // 2
        rows: list[np.ndarray] = []
        for pair in zip_longest(self.medoid_successes(half), self.deepest_successes(k - half)):
            for row in pair:
                if row is not None and not any(np.array_equal(row, r) for r in rows):
                    rows.append(row)
        return np.array(rows[:k]).reshape(-1, self.dim)

    def deepest_successes(self, k: int) -> np.ndarray:
        """The k told successes farthest from every told failure, those with another success
        closer than their nearest failure first (ties: the higher reward); none without a
        failure."""
        S, F, reward = self._told_points()
        if len(S) == 0 or len(F) == 0:
            return np.empty((0, self.dim))
        clearance = pairwise(S, F, lambda d: d.min(axis=1))
        nearest = pairwise(S, S, lambda d: np.where(d > 0, d, np.inf).min(axis=1))
        supported = nearest < clearance
        order = np.lexsort((reward, clearance))[::-1]  # clearance, then reward, descending
        order = np.concatenate([order[supported[order]], order[~supported[order]]])
        return S[order[:k]].copy()

    def map_weights(self) -> tuple[np.ndarray, np.ndarray]:
        return self.success_map.weights.copy(), self.failure_map.weights.copy()

    def nearest_success_neuron(self, unit) -> np.ndarray:
        """The success-map neuron winning for ``unit`` (eq. (1))."""
        return self.success_map.weights[self.success_map.winner(np.asarray(unit, dtype=float))]

    def go(self, U: np.ndarray) -> np.ndarray:
        """The go/no-go decision of eq. (3) for each row of U (no learning, no RNG)."""
        return self.margin(U) > self.vigilance

    # ----- status and state ----------------------------------------------------------------
    def status(self) -> dict:
        return {
            "vigilance": self.vigilance,
            "n_success": self.n_success,
            "n_failure": self.n_failure,
            "rejections": self.rejections,
            "saturations": self.saturations,
        }

    def state_dict(self) -> dict:
        return {
            "rng": rng_state(self.rng),
            "success_map": self.success_map.state_dict(),
            "failure_map": self.failure_map.state_dict(),
            "success_reward": self.success_reward.state_dict(),
            "failure_reward": self.failure_reward.state_dict(),
            "vigilance": self.vigilance,
            "n_success": self.n_success,
            "n_failure": self.n_failure,
            "rejections": self.rejections,
            "saturations": self.saturations,
            "best_unit": None if self.best_unit is None else self.best_unit.tolist(),
            "best_reward": None if self.best_unit is None else self.best_reward,
            "best_failures": [[r, u.tolist()] for r, u in self.best_failures],
            **({"told": self.told} if self.config.recommendation != "best" else {}),
        }

    def load_state_dict(self, state: Mapping) -> None:
        self.rng = rng_from_state(state["rng"])
        self.success_map.load_state_dict(state["success_map"])
        self.failure_map.load_state_dict(state["failure_map"])
        self.success_reward.load_state_dict(state["success_reward"])
        self.failure_reward.load_state_dict(state["failure_reward"])
        self.vigilance = float(checks.number("state vigilance", state["vigilance"]))
        for key in ("n_success", "n_failure", "rejections", "saturations"):
            setattr(self, key, checks.integer(f"state {key}", state[key], 0))
        self.best_failures = [
            (float(r), np.asarray(u, dtype=float)) for r, u in state.get("best_failures", [])
        ]
        if state["best_unit"] is None:
            self.best_unit, self.best_reward = None, -math.inf
        else:
            self.best_unit = np.asarray(state["best_unit"], dtype=float)
            self.best_reward = float(checks.number("state best_reward", state["best_reward"]))
        self.told = [list(t) for t in state.get("told", [])]


def _medoid(S: np.ndarray) -> np.ndarray:
    """The row of S with the smallest summed distance to the other rows (ties: the first)."""
    total = pairwise(S, S, lambda d: d.sum(axis=1))
    return S[int(np.argmin(total))].copy()


def pairwise(A: np.ndarray, B: np.ndarray, reduce) -> np.ndarray:
    """``reduce`` (row-wise) of the Euclidean distances from each row of A to all rows of B,
    a block of PAIRWISE_ROWS rows of A at a time."""
    out = [
        reduce(np.sqrt(((A[i : i + PAIRWISE_ROWS, None, :] - B[None, :, :]) ** 2).sum(-1)))
        for i in range(0, len(A), PAIRWISE_ROWS)
    ]
    return np.concatenate(out)


class SuccessFailureMaps:
    """The public view of an optimizer's success and failure maps (``self.learner``), for
    studies and benchmarks: map weights, the winning success neuron, the go/no-go decision and
    its margin."""

    learner: SuccessFailureLearner

    def map_weights(self) -> tuple[np.ndarray, np.ndarray]:
        """(success map neurons, failure map neurons) in the unit box (copies)."""
        return self.learner.map_weights()

    def nearest_success_neuron(self, unit) -> np.ndarray:
        """The success-map neuron winning for the unit-box point ``unit`` (eq. (1))."""
        return self.learner.nearest_success_neuron(unit)

    def go(self, U: np.ndarray) -> np.ndarray:
        """Eq. (3)'s go decision for each unit-box row of U at the current vigilance."""
        return self.learner.go(U)

    def margin(self, U: np.ndarray) -> np.ndarray:
        """d_f - d_s (eqs. (1)-(2)) for each unit-box row of U: eq. (3) says go at a vigilance
        below it."""
        return self.learner.margin(np.asarray(U, dtype=float))

    def recommendations(self, k: int) -> np.ndarray:
        """``recommend()`` first, then the rule's further candidates (``medoid`` /
        ``deepest``: told successes; ``best``: ``recommend()`` alone)."""
        if self.learner.config.recommendation == "best":
            return super().recommendations(k)
        checks.integer("k", k, 1)
        return self.to_physical(self.learner.recommend_units(k))


@register("qarl")
class QARL(SuccessFailureMaps, Optimizer):
    """Success-failure learning with qualitative adaptive reward (the paper, Fig. 5).

    Options: ``QARLConfig`` (``hybrid.options("qarl")``). ``recommend()`` is the success-map
    neuron closest to the trial with the maximal reward (Sec. II-F), None before the first
    success; ``recommendation="medoid"`` / ``"deepest"``: a told success inside the success region.
    """

    Options = QARLConfig
    presets = {"paper": PAPER_PRESET}

    def __init__(self, bounds, seed: int = 0, **options):
        super().__init__(bounds, seed, **options)
        self.learner = SuccessFailureLearner(
            self.dim, np.random.default_rng(self.seed), self.config
        )

    def status(self) -> dict:
        return {"phase": "qarl", **self.learner.status()}

    def recommend(self):
        unit = self.learner.recommend_unit()
        return None if unit is None else self.to_physical(unit)

    def _ask_unit(self, n: int) -> np.ndarray:
        return self.learner.screen(n)

    def _tell_unit(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        self.learner.learn(U, outcomes, adapt_vigilance=self.config.adaptive_vigilance)

    def _state(self) -> dict:
        return self.learner.state_dict()

    def _load_state(self, state: Mapping) -> None:
        self.learner.load_state_dict(state)
