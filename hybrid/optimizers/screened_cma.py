"""CMA-ES inside the success region, every sample screened by the go/no-go decision first.

The hybrid's region phase (``region_search="screened_cma"``, the default; the report's pure QARL
phase is ``"qarl"``). It continues the CMA-ES of the search phase, but before a sample becomes a
trial it is judged by the early-warning decision of eq. (3) — go when d_f - d_s > s_vig — with
two changes that make the decision sharp where CMA-ES samples:

* the memory: d_s / d_f are the distances to the nearest success / failure among every trial
  evaluated so far (``memory="trials"``: the limit of a map with one neuron per trial), or to
  the nearest success / failure map neuron (``memory="maps"``: the paper's two SOMs);
* the metric: distances are measured in the coordinates of the current CMA-ES distribution,
  z = D^-1 B^T (x - y) / sigma (pycma's C = B D^2 B^T), so "near" means near on the scale
  CMA-ES is searching at, along each of its axes.

A no-go sample is not evaluated: it is told to pycma as a *virtual failure*, ranked below every
evaluated outcome of its generation and, among the virtual ones, by its margin d_f - d_s. So
CMA-ES learns to move away from predicted falls for free, and its step-size and covariance
adaptation see the whole generation instead of a resampled, centre-biased one.

The start. With ``region_sigma_factor`` = kappa > 0 (the hybrid's default: 0.5) the region phase
restarts CMA-ES at the best success with step size sigma = kappa x d_f / sqrt(dim), d_f the
distance from that success to its nearest failure (the region is no wider than d_f where it was
found). With kappa = 0 (``ScreenConfig``'s default) it continues the search phase's CMA-ES: its
mean, step size and covariance have followed the failures' rewards to the region and point along
it. Measured (docs/measurements.md): the restart alone falls less on the toy landscapes at dims 5
and 10, but on the compliant robot its best gait was slower (it refines the part of the region
where the first success was found); with the success-share step rule below it can grow again.

Step size. ``success_step_rate`` = c > 0 adds a success-share rule on top of pycma's own step
adaptation: after each told generation, sigma x exp(c sum(s_i - r / (1 + r))) over its evaluated
samples (s_i = 1 for a success), r = ``target_success_ratio``. A step that finds more successes
than Algorithm 1's target share is smaller than the region there, so it grows; one that fails
more often shrinks. With a region restart (``region_sigma_factor`` > 0), whose step is set from
the clearance where the region was entered, this lets the step grow again when the region is
wider than that clearance. 0 (the default) leaves the step to pycma.

Vigilance. Algorithm 1 with a target: after every region-phase trial, s_vig falls by
``vigilance_step`` when N_s > r N_f and rises when N_s < r N_f, where N_s / N_f count the
region phase's trials and r = ``target_success_ratio`` (the paper's Algorithm 1 is r = 1, which
steers the failure share to one half). The saturation rule of Sec. IV-C stays: after
``max_rejections`` consecutive no-go samples s_vig falls by one step.

Anti-windup. With ``vigilance_go_floor`` = g > 0 (the hybrid's default: 0.5) s_vig rises only
while at least a share g of the generation's screened samples went: once the screen rejects most
of what CMA-ES proposes, the failures that remain come from where no trial has been yet, which
no vigilance can foresee, and raising it further only keeps the samples next to known successes.
Measured (docs/measurements.md): on the thin band at dim 5 the vigilance climbed to +2.7 step units,
the best success stalled near 0.03 and one ``ask`` told 137 000 virtual failures before the
saturation rule let a sample through. The step-size rules shrink the step instead. With g > 0,
too, a generation whose samples were all vetoed is told to pycma (its mean and covariance move
away from the predicted falls) but keeps its step size: the margins are measured in units of
the step itself, so pycma's step-size control would be judging the step by a scale it sets (on
the compliant robot, with the floor alone, 24 such generations in a row grew the step 23-fold
and the next trials fell). 0 (``ScreenConfig``'s default) is neither: Algorithm 1 unbounded, pycma's step always.

Step collapse. With ``collapse_ratio`` = q > 0 (the hybrid's default: 0.01) and the success-share
rule on: once the step is below q x the step this CMA-ES (re)started with while fewer than half
of the last ``COLLAPSE_WINDOW`` (20) evaluated samples succeeded, shrinking has not bought what
it is for (in a region with an interior most samples near a success succeed at a hundredth of
the start's step). The outcome is then not a function of the point at the scale searched: on the
NAO the region phase's samples, 1e-5 apart and closer, walked or fell as if by a coin (30 of
112 and 24 of 168 walked while the step was below 1e-4) as the step shrank towards 1e-8. CMA-ES restarts at the best success (``restart_sigma``) and
the success-share rule stays off for the region: pycma's own step control alone, as plain CMA-ES
searches such a problem. 0 (``ScreenConfig``'s default) is the previous versions' region phase.

Unscreened after a collapse. With ``collapse_unscreened`` (the hybrid's default) the screen is off
after a collapse too, for as long as this sampler searches (a region the hybrid opens or returns
to later starts screened): every sample is tried and the vigilance stays where it was. The
collapse has shown that the nearest trial's outcome does not foretell a sample's, which is the
premise of eq. (3); kept on, the screen vetoes every sample whose nearest trial fell (most of
them, where 7 in 10 fall at random), the virtual failures it tells rank the samples nearest the
known successes first, and pycma's step shrinks again around the first successes: on chaotic toy
regions (a fixed coin of each point deciding, 3 in 10 succeeding) the region phase then stayed
near where it entered and its best success ended at 0.66-0.94 of the best quality by median,
plain CMA-ES's at 0.81-1.00 (docs/measurements.md, "Chaotic regions"). False
(``ScreenConfig``'s default) keeps the screen on.

Batches. A generation holds pycma's samples; its go samples are handed out in order and, when an
``ask`` needs more go samples than the generation has, more are drawn from the same distribution
(pycma accepts a tell with more solutions than its popsize). Go samples an ``ask`` did not hand
out are dropped from the generation, so a generation is told as soon as its handed samples are.
When pycma's termination criteria hold (or its covariance degenerates) CMA-ES is restarted at the
best success with step size ``restart_sigma``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

import checks

from ..base import Outcome
from .cmaes import MATCH_TOLERANCE, CMAEngine, outcome_costs
from .preselection import sampling_transform

MEMORIES = ("trials", "maps")
COLLAPSE_WINDOW = 20  # evaluated samples the step-collapse rule judges the success share by
REAL, VIRTUAL = "real", "virtual"


@dataclass(frozen=True)
class ScreenConfig:
    """Options of the screened region search (see the module docstring)."""

    target_success_ratio: float = 9.0  # r of Algorithm 1: N_s / N_f aimed at (paper: 1)
    vigilance_step: float = 0.02  # in units of the CMA-ES step (whitened distance)
    max_rejections: int = 1000  # saturation rule, in consecutive no-go samples
    memory: str = "trials"
    restart_sigma: float = 0.05  # unit-box step size of a restart at the best success
    region_sigma_factor: float = 0.0  # kappa of a region restart (0: continue the search's CMA-ES)
    success_step_rate: float = 0.0  # c of the success-share step rule (0: CMA-ES's own step)
    vigilance_go_floor: float = 0.0  # g of the anti-windup (0: s_vig rises without bound)
    collapse_ratio: float = 0.0  # the step-collapse rule's ratio (0: off)
    collapse_unscreened: bool = False  # after a step collapse every sample is tried

    def __post_init__(self):
        checks.positive("target_success_ratio", self.target_success_ratio)
        checks.positive("vigilance_step", self.vigilance_step)
        checks.integer("max_rejections", self.max_rejections, 1)
        checks.choice("memory", self.memory, MEMORIES)
        checks.positive("restart_sigma", self.restart_sigma, 1.0)
        checks.number("region_sigma_factor", self.region_sigma_factor, 0.0)
        checks.number("success_step_rate", self.success_step_rate, 0.0)
        checks.number("vigilance_go_floor", self.vigilance_go_floor, 0.0, 1.0)
        checks.number("collapse_ratio", self.collapse_ratio, 0.0, 1.0)
        checks.flag("collapse_unscreened", self.collapse_unscreened)


Memory = Callable[[], tuple[np.ndarray, np.ndarray]]  # () -> (points (m, dim), success (m,))


class ScreenedCMA:
    """The region phase's sampler: ``ask(n)`` go samples, ``tell`` their outcomes in order.

    ``engine`` is the search phase's CMA-ES (its distribution and random stream continue);
    ``memory()`` returns the points the decision measures against and whether each is a success;
    ``best_point()`` the best success's unit point (where a restart begins).
    """

    def __init__(
        self,
        engine: CMAEngine,
        config: ScreenConfig,
        memory: Memory,
        best_point: Callable[[], np.ndarray],
    ):
        self.engine, self.config, self.memory = engine, config, memory
        self.best_point = best_point  # the best success's unit point: where a restart begins
        self.vigilance = 0.0
        self.n_success = self.n_failure = 0
        self.rejections = 0
        self.screened = self.passed = 0  # this generation's screened samples / those that went
        self.restarts = 0
        self.virtual_told = 0
        self.recent: list[bool] = []  # the last COLLAPSE_WINDOW evaluated outcomes' success
        self.collapses = 0  # step collapses (the success-share rule is off after the first)
        # The generation: [unit point, kind, Outcome (real, once told) or margin (virtual)].
        self.generation: list[list] = []
        self.handed: list[int] = []  # generation indices asked and not yet told, in ask order
        if not self._start_at_the_region():
            self._adopt(engine)

    @property
    def es(self):
        return self.engine.es

    def _start_at_the_region(self) -> bool:
        """CMA-ES restarted at the best success with sigma = kappa d_f / sqrt(dim), d_f the
        success's distance to its nearest failure (unit box): the search phase's step size was
        set by how far away the region was, but the region is no wider than d_f where it was
        found. False (and nothing changed) with kappa = 0 or without a failure."""
        points, success = self.memory()
        if self.config.region_sigma_factor == 0 or not success.any() or success.all():
            return False
        start = np.clip(self.best_point(), 0.0, 1.0)
        d_f = float(np.min(np.linalg.norm(points[~success] - start, axis=1)))
        sigma = self.config.region_sigma_factor * d_f / math.sqrt(len(start))
        sigma = float(np.clip(sigma, 1e-6, 1.0))
        import cma

        inopts = dict(self.engine.es.inopts)
        self.engine.generation, self.engine.handed, self.engine.told = [], 0, []
        self.engine.es = cma.CMAEvolutionStrategy(start, sigma, inopts)
        return True

    def _adopt(self, engine: CMAEngine) -> None:
        """Take over the search phase's generation: told points stay real, unasked ones are
        screened (the engine's buffer is left empty)."""
        told = len(engine.told)
        for x, outcome in zip(engine.generation[:told], engine.told):
            self.generation.append([x, REAL, outcome])
        rest = engine.generation[engine.handed :]
        engine.generation, engine.handed, engine.told = [], 0, []
        if rest:
            self._screen_into_generation(np.array(rest), hand_out=False)

    # ----- the decision ---------------------------------------------------------------------
    @property
    def unscreened(self) -> bool:
        """The screen is off: a step collapse with ``collapse_unscreened``."""
        return self.config.collapse_unscreened and self.collapses > 0

    def margins(self, X: np.ndarray) -> np.ndarray:
        """d_f - d_s of eq. (3) for each row of X, in the whitened CMA-ES metric (+inf, a
        go, for every row once ``unscreened``)."""
        if self.unscreened:
            return np.full(len(X), math.inf)
        points, success = self.memory()
        if not success.any():
            return np.full(len(X), -math.inf)
        transform = sampling_transform(self.es)
        Z = X @ transform
        P = points @ transform
        sq = np.sum(Z * Z, axis=1)[:, None] + np.sum(P * P, axis=1)[None, :] - 2.0 * Z @ P.T
        dist = np.sqrt(np.maximum(sq, 0.0))
        d_s = dist[:, success].min(axis=1)
        d_f = dist[:, ~success].min(axis=1) if (~success).any() else np.full(len(X), math.inf)
        return d_f - d_s

    # ----- ask ------------------------------------------------------------------------------
    def ask(self, n: int) -> np.ndarray:
        out: list[np.ndarray] = []
        queue: list[int] = []
        while len(out) < n:
            if queue:
                i = queue.pop(0)
                self.handed.append(i)
                out.append(self.generation[i][0])
                continue
            if self._complete():
                self._tell_generation()
            count = None if not self.generation else max(2, n - len(out))
            X = np.array(
                [
                    np.asarray(x, dtype=float)
                    for x in (self.es.ask() if count is None else self.es.ask(count))
                ]
            )
            queue = self._screen_into_generation(X, hand_out=True)
        self._drop(queue)
        return np.array(out)

    def _screen_into_generation(self, X: np.ndarray, hand_out: bool) -> list[int]:
        margins = self.margins(X)
        go = margins > self.vigilance  # eq. (3): EWS = 0
        self.screened += len(X)
        self.passed += int(go.sum())
        queue = []
        for x, g, m in zip(X, go, margins):
            if g and hand_out:
                queue.append(len(self.generation))
                self.generation.append([x, REAL, None])
            elif not g:
                self.generation.append([x, VIRTUAL, float(m)])
        if go.any():
            self.rejections = 0
        else:
            self.rejections += len(X)
            if self.rejections >= self.config.max_rejections:  # Sec. IV-C saturation rule
                self.vigilance -= self.config.vigilance_step
                self.rejections = 0
        return queue

    def _drop(self, unused: list[int]) -> None:
        """Go samples an ask did not hand out leave the generation (never sampled, for pycma)."""
        if not unused:
            return
        drop = set(unused)
        new_index, kept = {}, []
        for j, entry in enumerate(self.generation):
            if j not in drop:
                new_index[j] = len(kept)
                kept.append(entry)
        self.generation = kept
        self.handed = [new_index[j] for j in self.handed]

    # ----- tell -----------------------------------------------------------------------------
    def check_told(self, U: np.ndarray) -> None:
        if U.shape[0] > len(self.handed):
            raise ValueError(
                f"tell: {U.shape[0]} points told but only {len(self.handed)} asked and not yet told"
            )
        expected = np.array([self.generation[i][0] for i in self.handed[: U.shape[0]]])
        if not np.allclose(U, expected, rtol=0.0, atol=MATCH_TOLERANCE):
            raise ValueError(
                "tell: the points do not match the asked points; tell the asked "
                "points in the order they were asked"
            )

    def tell(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        self.check_told(U)
        for outcome in outcomes:
            self.generation[self.handed.pop(0)][2] = outcome
            self._adapt_vigilance(outcome.success)
            self.recent = (self.recent + [outcome.success])[-COLLAPSE_WINDOW:]
        if self._complete():
            self._tell_generation()

    def _adapt_vigilance(self, success: bool) -> None:
        """Algorithm 1 aiming at N_s / N_f = target_success_ratio over the region phase."""
        self.n_success += success
        self.n_failure += not success
        if self.unscreened:
            return  # no screen left for the vigilance to steer
        target = self.config.target_success_ratio * self.n_failure
        if self.n_success > target:
            self.vigilance -= self.config.vigilance_step
        elif self.n_success < target and not self._screen_saturated():
            self.vigilance += self.config.vigilance_step

    def _screen_saturated(self) -> bool:
        """The anti-windup's test: fewer than a share g of this generation's samples went."""
        floor = self.config.vigilance_go_floor
        return floor > 0 and self.screened > 0 and self.passed < floor * self.screened

    def _complete(self) -> bool:
        return (
            len(self.generation) >= self.es.popsize
            and not self.handed
            and all(e[2] is not None for e in self.generation)
        )

    def _tell_generation(self) -> None:
        real = [e[2] for e in self.generation if e[1] == REAL]
        real_costs = outcome_costs(real)
        below = max(real_costs, default=0.0) + 1.0  # below every evaluated outcome
        virtual = [e[2] for e in self.generation if e[1] == VIRTUAL]
        best_margin = max((m for m in virtual if math.isfinite(m)), default=0.0)
        costs, next_real = [], iter(real_costs)
        for _, kind, value in self.generation:
            if kind == REAL:
                costs.append(next(next_real))
            else:  # virtual failures rank by their margin: nearer "go" is better
                gap = best_margin - value if math.isfinite(value) else 1e6
                costs.append(below + gap)
        self.virtual_told += len(virtual)
        sigma = self.es.sigma
        self.es.tell([e[0] for e in self.generation], costs)
        if not real and self.config.vigilance_go_floor > 0:  # margins are in units of sigma
            self.es.sigma = sigma
        self._scale_step(real)
        self.generation, self.handed = [], []
        self.screened = self.passed = 0
        if self._step_collapsed():
            self.collapses += 1
            self._restart()
        elif self.es.stop() or not np.all(np.isfinite(self.es.sm.D)):
            self._restart()

    def _scale_step(self, real: list[Outcome]) -> None:
        """The success-share step rule: sigma x exp(c sum(s - r / (1 + r))) over the
        generation's evaluated samples, so the step grows while more of them succeed than
        Algorithm 1's target share and shrinks while fewer do."""
        rate = self.config.success_step_rate
        if rate == 0 or not real or self.collapses:
            return
        share = self.config.target_success_ratio / (1.0 + self.config.target_success_ratio)
        excess = sum(float(o.success) - share for o in real)
        self.es.sigma = float(np.clip(self.es.sigma * math.exp(rate * excess), 1e-8, 1.0))

    def _step_collapsed(self) -> bool:
        """The step collapse: with the success-share rule on, the step has fallen below
        ``collapse_ratio`` x the step this CMA-ES (re)started with, yet fewer than half of the
        last ``COLLAPSE_WINDOW`` evaluated samples succeeded. The rule shrinks the step so that
        more samples land inside the region, which holds for any region with an interior: at a
        step a hundredth of the start's, most samples near a success succeed. Where they still
        do not, the outcome is not a function of the point at that scale (a chaotic walk:
        the NAO's region-phase samples 1e-5 apart fell or walked as if by a coin), and a
        smaller step only repeats the same trial. CMA-ES then restarts at the best success
        (``restart_sigma``) and the rule stays off for this region: pycma's own step control
        alone, as plain CMA-ES searches such a problem."""
        ratio = self.config.collapse_ratio
        if ratio == 0 or self.config.success_step_rate == 0 or self.collapses:
            return False
        if len(self.recent) < COLLAPSE_WINDOW or 2 * sum(self.recent) >= len(self.recent):
            return False
        return self.es.sigma < ratio * self.es.sigma0

    def _restart(self) -> None:
        """CMA-ES again at the best success so far, with step size ``restart_sigma``."""
        import cma

        self.engine.es = cma.CMAEvolutionStrategy(
            np.clip(self.best_point(), 0.0, 1.0),
            self.config.restart_sigma,
            dict(self.engine.es.inopts),
        )
        self.restarts += 1

    def converged(self, step_ratio: float) -> bool:
        """The CMA-ES step is below ``step_ratio`` x the step it (re)started with, and nothing
        asked is waiting to be told."""
        return not self.handed and self.es.sigma < step_ratio * self.es.sigma0

    # ----- state ----------------------------------------------------------------------------
    def status(self) -> dict:
        return {
            "vigilance": self.vigilance,
            "region_successes": self.n_success,
            "region_failures": self.n_failure,
            "virtual_told": self.virtual_told,
            "region_restarts": self.restarts,
            "step_collapses": self.collapses,
            "sigma": float(self.es.sigma),
        }

    def state_dict(self) -> dict:
        def entry(e):
            value = e[2].to_dict() if isinstance(e[2], Outcome) else e[2]
            return [e[0].tolist(), e[1], value]

        return {
            "engine": self.engine.state_dict(),
            "vigilance": self.vigilance,
            "n_success": self.n_success,
            "n_failure": self.n_failure,
            "rejections": self.rejections,
            "screened": self.screened,
            "passed": self.passed,
            "restarts": self.restarts,
            "virtual_told": self.virtual_told,
            "generation": [entry(e) for e in self.generation],
            "handed": list(self.handed),
            "recent": list(self.recent),
            "collapses": self.collapses,
        }

    def load_state_dict(self, state: Mapping) -> None:
        self.engine.load_state_dict(state["engine"])
        self.vigilance = float(state["vigilance"])
        for key in ("n_success", "n_failure", "rejections", "restarts", "virtual_told"):
            setattr(self, key, self._count(state, key))
        # states written before the anti-windup have no generation counters: none screened
        self.screened = self._count(state, "screened", 0)
        self.passed = self._count(state, "passed", 0)
        if self.passed > self.screened:
            raise ValueError(f"state passed={self.passed}: expected <= screened={self.screened}")
        # states written before the step-collapse rule: no recent outcomes, no collapse
        self.collapses = self._count(state, "collapses", 0)
        recent = state.get("recent", [])
        if not isinstance(recent, list) or any(not isinstance(v, bool) for v in recent):
            raise ValueError(f"state recent={recent!r}: expected a list of booleans")
        self.recent = recent[-COLLAPSE_WINDOW:]
        self._load_generation(state)

    @staticmethod
    def _count(state: Mapping, key: str, default: int | None = None) -> int:
        value = state[key] if default is None else state.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"state {key}={value!r}: expected an int >= 0")
        return value

    def _load_generation(self, state: Mapping) -> None:
        generation = []
        for x, kind, value in state["generation"]:
            if kind not in (REAL, VIRTUAL):
                raise ValueError(f"state generation kind={kind!r}: expected 'real' or 'virtual'")
            if kind == REAL and value is not None:
                value = Outcome.from_dict(value)
            elif kind == VIRTUAL:
                value = float(value)
            generation.append([np.asarray(x, dtype=float), kind, value])
        handed = [int(i) for i in state["handed"]]
        if any(not 0 <= i < len(generation) for i in handed):
            raise ValueError("state handed: an index outside the generation")
        self.generation, self.handed = generation, handed
