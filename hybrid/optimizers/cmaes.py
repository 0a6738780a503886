"""``cmaes``: pure CMA-ES through pycma's ``CMAEvolutionStrategy`` ask/tell, in the unit box.

Ranking of outcomes (pycma minimises): a failure costs ``-reward`` and a success costs
``-reward - offset`` with ``offset = max(0, max_f r_f - min_s r_s) + margin`` (margin =
max(1, 1e-6 max |r|), so rounding cannot close the gap) computed from the generation's own outcomes: every success ranks
strictly above every failure, failures rank by their reward (survival) and successes by theirs
(quality). Two rewards of one class closer than the rounding of the offset tie (pycma ranks ties
equally).

Determinism: pycma's ``seed`` option seeds numpy's *global* RNG, so it is set to NaN ("do
nothing") and ``randn`` draws from the optimizer's own ``np.random.Generator``; the global RNG is
never touched. The state is plain JSON data (``hybrid.optimizers.cma_state``: pycma's mean, sigma, C/B/D,
paths, histories and counters; the Generator's state; the buffers of handed-out and told
points), loaded onto a freshly built strategy with validation, never unpickled; it is meant for
the pycma version that wrote it (``state["es"]["pycma"]``).

Batches: pycma's population is buffered and handed out across ``ask`` calls; ``es.tell`` is
called once every point of the generation has been told (points must be told in the order they
were asked). If one ``ask`` needs more points than the generation has left before it is told,
the generation is enlarged with ``es.ask(number=k)`` from the same distribution (pycma accepts a
tell with more than ``popsize`` solutions).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np

import checks

from ..base import Optimizer, Outcome, rng_from_state, rng_state
from ..declaration import option
from ..registry import register
from .cma_state import check_engine_state, es_state, load_es_state
from .preselection import Surrogate, preselect

DEFAULT_SIGMA0 = 0.25
X0_CHOICES = ("random", "center")
MATCH_TOLERANCE = 1e-9
MAX_POPSIZE = 10_000  # pycma builds popsize x dim arrays per generation


class GeneratorRandn:
    """pycma's ``randn(lam, N)`` drawing from a numpy Generator (picklable)."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def __call__(self, *shape):
        return self.rng.standard_normal(shape)


def outcome_costs(outcomes: Sequence[Outcome]) -> list[float]:
    """pycma costs with every success strictly below (better than) every failure."""
    success = [o.reward for o in outcomes if o.success]
    failure = [o.reward for o in outcomes if not o.success]
    offset = 0.0
    if success and failure:
        margin = max(1.0, 1e-6 * max(abs(r) for r in success + failure))  # beats rounding
        offset = max(0.0, max(failure) - min(success)) + margin
    return [-o.reward - offset if o.success else -o.reward for o in outcomes]


@dataclass(frozen=True)
class CMAConfig:
    """The options of ``cmaes`` (and of the hybrid's CMA-ES phase): pycma's settings."""

    sigma0: float = option(DEFAULT_SIGMA0, "initial step size, in unit-box units, in (0, 1]")
    popsize: int | None = option(None, "population size; None: pycma's 4 + 3 ln dim")
    x0: str = option("random", 'the start: "random" (uniform, drawn from the seed) or "center"')
    evaluate_x0: bool = option(
        False,
        "make the start itself the first sample (pycma's "
        "inject), not only the mean of the first generation",
    )

    def __post_init__(self):
        checks.positive("sigma0", self.sigma0, 1.0)
        checks.integer("popsize", self.popsize, 2, MAX_POPSIZE, none=True)
        checks.choice("x0", self.x0, X0_CHOICES)
        checks.flag("evaluate_x0", self.evaluate_x0)


class CMAEngine:
    """pycma in [0, 1]^dim with a population buffer; shared by ``cmaes`` and ``hybrid``."""

    def __init__(
        self,
        dim: int,
        rng: np.random.Generator,
        config: CMAConfig,
        mean=None,
        surrogate: Callable[[object], Surrogate | None] | None = None,
        candidates: int = 1,
    ):
        """``mean``: the start in the unit box (None: ``config.x0``, drawn from ``rng``).
        ``surrogate``, ``candidates``: pre-selection (``hybrid.optimizers.preselection``): with
        ``candidates`` > 1, the first sample of each draw is pycma's and the others are those
        ``surrogate(es)`` ranks best among ``candidates`` x as many draws (while it returns
        None, all are pycma's samples)."""
        self.surrogate = surrogate
        self.candidates = candidates
        self.randn = GeneratorRandn(rng)
        if mean is not None:
            mean = np.asarray(mean, dtype=float)
        elif config.x0 == "random":
            mean = rng.random(dim)
        else:
            mean = np.full(dim, 0.5)
        opts = {
            "bounds": [0.0, 1.0],
            "BoundaryHandler": "BoundTransform",
            "seed": np.nan,
            "randn": self.randn,
            "verbose": -9,
            "verb_log": 0,
            "verb_disp": 0,
        }
        if config.popsize is not None:
            opts["popsize"] = config.popsize
        import cma  # imported here: it pulls in scipy.stats (~2 s), which workers never need

        self.es = cma.CMAEvolutionStrategy(mean, config.sigma0, opts)
        if config.evaluate_x0:
            self.es.inject([mean], force=True)
        self.generation: list[np.ndarray] = []  # pycma's solutions of the current generation
        self.handed = 0  # how many of them were asked
        self.told: list[Outcome] = []  # outcomes of generation[:len(told)]

    @property
    def rng(self) -> np.random.Generator:
        return self.randn.rng

    @property
    def stopped(self) -> bool:
        """pycma's termination criteria hold and nothing is waiting to be told."""
        return not self.generation and bool(self.es.stop())

    @property
    def pending(self) -> int:
        """Points asked but not yet told."""
        return self.handed - len(self.told)

    def ask(self, n: int) -> np.ndarray:
        if not self.generation:
            self.generation = self._draw(None)
        shortfall = self.handed + n - len(self.generation)
        if shortfall > 0:
            self.generation += self._draw(shortfall)
        out = np.array(self.generation[self.handed : self.handed + n])
        self.handed += n
        return out

    def _draw(self, count: int | None) -> list[np.ndarray]:
        """``count`` new samples (None: a generation of pycma's popsize), pre-selected from
        ``candidates`` x as many when there is a surrogate."""
        model = None
        if self.candidates > 1 and self.surrogate is not None:
            model = self.surrogate(self.es)
        if model is None:
            drawn = self.es.ask() if count is None else self.es.ask(count)
            return [np.asarray(x, dtype=float) for x in drawn]
        k = self.es.popsize if count is None else count
        # the first sample stays pycma's draw: a model is refuted only by trials where it
        # predicts badly, so CMA-ES keeps one sample per draw the model did not choose
        plain = [np.asarray(x, dtype=float) for x in self.es.ask(1)] if k > 1 else []
        chosen = k - len(plain)
        candidates = np.array(self.es.ask(self.candidates * chosen), dtype=float)
        return plain + list(preselect(candidates, model, chosen))

    def check_told(self, U: np.ndarray) -> None:
        """Refuse points that are not the next asked, untold ones (in order)."""
        if U.shape[0] > self.pending:
            raise ValueError(
                f"tell: {U.shape[0]} points told but only {self.pending} asked "
                "and not yet told (CMA-ES learns only from its own samples)"
            )
        start = len(self.told)
        expected = np.array(self.generation[start : start + U.shape[0]])
        if not np.allclose(U, expected, rtol=0.0, atol=MATCH_TOLERANCE):
            i = int(
                np.flatnonzero(
                    ~np.all(np.isclose(U, expected, rtol=0.0, atol=MATCH_TOLERANCE), axis=1)
                )[0]
            )
            raise ValueError(
                f"tell: point {i} does not match the asked point; tell the asked "
                "points in the order they were asked"
            )

    def tell(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        self.check_told(U)
        self.told += outcomes
        if len(self.told) == len(self.generation):
            self.es.tell(self.generation, outcome_costs(self.told))
            self.generation, self.handed, self.told = [], 0, []

    def state_dict(self) -> dict:
        """Plain JSON data: pycma's strategy (``hybrid.optimizers.cma_state``), the Generator behind its
        ``randn`` and the population buffer. No pickle: loading it can only set numbers."""
        return {
            "es": es_state(self.es),
            "rng": rng_state(self.rng),
            "generation": [x.tolist() for x in self.generation],
            "handed": self.handed,
            "told": [o.to_dict() for o in self.told],
        }

    def load_state_dict(self, state: Mapping) -> None:
        """Inverse of ``state_dict``, validated: a fresh strategy built with this engine's options
        receives the stored data; a malformed or foreign state raises ValueError."""
        state = check_engine_state(state, int(self.es.N))
        import cma

        rng = rng_from_state(state["rng"])
        fresh = cma.CMAEvolutionStrategy(self.es.x0, self.es.sigma0, dict(self.es.inopts))
        load_es_state(fresh, state["es"])
        self.randn.rng = rng  # the fresh strategy draws through this engine's randn
        self.es = fresh
        self.generation = [np.asarray(x, dtype=float) for x in state["generation"]]
        self.handed = state["handed"]
        self.told = [Outcome.from_dict(o) for o in state["told"]]

    def status(self) -> dict:
        return {
            "sigma": float(self.es.sigma),
            "generation": int(self.es.countiter),
            "cma_stop": ",".join(sorted(self.es.stop())),
        }


@register("cmaes")
class CMAES(Optimizer):
    """Pure CMA-ES (pycma) with success-above-failure ranking.

    Options: ``CMAConfig`` (``hybrid.options("cmaes")``). ``recommend()`` is the best evaluated
    success, else None (pycma's mean is not a trial).
    """

    Options = CMAConfig

    def __init__(self, bounds, seed: int = 0, **options):
        super().__init__(bounds, seed, **options)
        self._engine = CMAEngine(self.dim, np.random.default_rng(self.seed), self.config)

    @property
    def stopped(self) -> bool:
        return self._engine.stopped

    def status(self) -> dict:
        return {"phase": "cmaes", **self._engine.status()}

    def _ask_unit(self, n: int) -> np.ndarray:
        return self._engine.ask(n)

    def _tell_unit(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        self._engine.tell(U, outcomes)

    def _state(self) -> dict:
        return self._engine.state_dict()

    def _load_state(self, state: Mapping) -> None:
        self._engine.load_state_dict(state)
