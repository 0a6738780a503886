"""The optimizer plugin API: `Outcome`, the `Optimizer` base class and its validation.

An optimizer is an object with ``ask`` / ``tell`` (in the spirit of pycma's
``CMAEvolutionStrategy`` and Nevergrad's ``Optimizer``). Subclasses work in the normalised box
[0, 1]^dim and implement ``_ask_unit`` / ``_tell_unit`` / ``_state`` / ``_load_state``; this base
class validates every input, maps between physical units and the box, and keeps the best success.

Exact points. ``ask`` remembers the unit points it handed out (up to ``ASKED_MEMORY`` not yet
told, in the state too); ``tell`` hands ``_tell_unit`` the exact unit point that was asked for
every told point that matches an asked one within ``1e-9`` of the bound widths (recomputing it
from the physical point would differ in the last bits), and ``to_unit(x)`` for any other point.

The plan. ``configure(budget=, batch_size=)`` tells an optimizer the run's budget and batch size
before its first ask (the runner calls it); ``planned_budget`` / ``planned_batch_size`` hold them
(None when not told), and the state carries them.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, is_dataclass
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

import checks

from . import declaration

ASKED_MEMORY = 10_000  # asked, not yet told unit points kept for exact tells (oldest dropped)


@dataclass(frozen=True)
class Outcome:
    """What one trial gave.

    ``reward`` is, for a failure, how far it got (e.g. the robot's survival time) and, for a
    success, its quality (speed, energy efficiency). Higher is better in both cases.
    """

    success: bool
    reward: float
    metrics: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.success, (bool, np.bool_)):
            raise TypeError(f"Outcome.success must be a bool, got {self.success!r}")
        if not checks.is_number(self.reward):  # a string or a bool is not a reward
            raise TypeError(f"Outcome.reward must be a real number, got {self.reward!r:.60}")
        reward = float(self.reward)
        if not math.isfinite(reward):
            raise ValueError(f"Outcome.reward must be finite, got {self.reward!r}")
        if not isinstance(self.metrics, Mapping):
            raise TypeError(
                f"Outcome.metrics must be a mapping of metric names to values, got "
                f"{self.metrics!r:.60}"
            )
        object.__setattr__(self, "success", bool(self.success))
        object.__setattr__(self, "reward", reward)
        object.__setattr__(self, "metrics", MappingProxyType(dict(self.metrics)))

    def __reduce__(self):
        # MappingProxyType cannot be pickled or deep-copied: rebuild from a plain dict
        return (type(self), (self.success, self.reward, dict(self.metrics)))

    def to_dict(self) -> dict:
        return {"success": self.success, "reward": self.reward, "metrics": dict(self.metrics)}

    @classmethod
    def from_dict(cls, data: Mapping) -> "Outcome":
        return cls(bool(data["success"]), float(data["reward"]), dict(data.get("metrics", {})))


MAX_BOUND = 1e12  # |lo|, |hi| above this leave no precision for unit-box steps
MIN_SPAN_REL = 1e-9  # hi - lo below this fraction of the bounds' magnitude: no steps
MAX_ASK = 100_000  # points per ask(n): beyond it, ask in several calls


def validate_bounds(bounds) -> np.ndarray:
    """Return bounds as a float array (dim, 2), refusing bad shapes, non-finite values,
    lo >= hi, magnitudes above MAX_BOUND and spans too small to sample."""
    try:
        arr = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError):  # ragged, or not numbers
        arr = None
    if arr is None or arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
        raise ValueError(f"bounds must be a sequence of (lo, hi) pairs{_first_bad_pair(bounds)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"bounds must be finite, got {bounds!r}")
    bad = np.flatnonzero(arr[:, 0] >= arr[:, 1])
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"bounds[{i}] = {(float(arr[i, 0]), float(arr[i, 1]))}: expected lo < hi")
    for i, (lo, hi) in enumerate(arr):
        if max(abs(lo), abs(hi)) > MAX_BOUND:
            raise ValueError(
                f"bounds[{i}] = {(float(lo), float(hi))}: expected values within +-{MAX_BOUND:g}"
            )
        if hi - lo < MIN_SPAN_REL * max(1.0, abs(lo), abs(hi)):
            raise ValueError(
                f"bounds[{i}] = {(float(lo), float(hi))}: the span {hi - lo:g} is "
                f"too small to sample (expected at least {MIN_SPAN_REL:g} of the "
                "bounds' magnitude)"
            )
    return arr


def _first_bad_pair(bounds) -> str:
    """', but bounds[i] = ...' naming the first entry that is not a pair of numbers (else the
    bounds themselves), for a one-line refusal."""
    if isinstance(bounds, (list, tuple)) and bounds:
        for i, pair in enumerate(bounds):
            is_pair = isinstance(pair, (list, tuple, np.ndarray)) and len(pair) == 2
            if not is_pair or not all(checks.is_number(v) for v in pair):
                return f", but bounds[{i}] = {pair!r:.60}"
    return f", got {bounds!r:.80}"


class Optimizer(ABC):
    """Base class of every optimizer, built-in or plugin.

    Subclasses declare their options once, as the fields of a frozen config dataclass named by
    ``Options`` (``hybrid.declaration``; ``defaults``: the instance with this class's defaults when
    they differ from the dataclass's, ``presets``: preset name -> option values), and call
    ``super().__init__(bounds, seed, **options)``, which refuses undeclared options and sets
    ``self.config``, the config made from them. (A plugin may instead take keyword-only
    ``__init__`` arguments and return them from ``options()``.)
    """

    name: str = ""
    Options: type | None = None
    defaults = None
    presets: Mapping[str, Mapping] = MappingProxyType({})

    def __init__(self, bounds, seed: int = 0, **options):
        self.bounds = validate_bounds(bounds)
        if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        self.config = declaration.build(type(self), options)
        self.seed = int(seed)
        self.dim = int(self.bounds.shape[0])
        self._best: tuple[np.ndarray, float] | None = None
        self.n_told = 0
        self.planned_budget: int | None = None
        self.planned_batch_size: int | None = None
        self._asked: list[np.ndarray] = []  # unit points asked and not yet told, in ask order
        self._past_first_ask = False  # configure() is refused from then on

    def configure(self, *, budget: int | None = None, batch_size: int | None = None) -> None:
        """The run's plan, told before the first ask: ``budget`` trials asked ``batch_size`` at a
        time (None = not known). The runner calls it; an optimizer that sizes itself on the plan
        (e.g. Nevergrad's budget and num_workers) reads ``planned_budget`` /
        ``planned_batch_size`` when it first asks, so a call after the first ask is refused
        (RuntimeError). Subclasses overriding it call ``super().configure(...)``."""
        if self._past_first_ask:
            raise RuntimeError(
                f"configure: {self.name or type(self).__name__} has already asked; "
                "expected configure(budget=, batch_size=) before the first ask"
            )
        for what, value in (("budget", budget), ("batch_size", batch_size)):
            if value is not None and (
                not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1
            ):
                raise ValueError(f"configure: {what}={value!r}: expected a positive int or None")
        self.planned_budget = None if budget is None else int(budget)
        self.planned_batch_size = None if batch_size is None else int(batch_size)

    # ----- the public API ----------------------------------------------------------------------
    def ask(self, n: int = 1) -> np.ndarray:
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1:
            raise ValueError(f"ask(n): n must be a positive int, got {n!r}")
        if n > MAX_ASK:
            raise ValueError(
                f"ask(n): n={n} is more than {MAX_ASK} points per call; ask in "
                "batches of at most that many"
            )
        if self.stopped:
            raise RuntimeError(f"{self.name or type(self).__name__} has stopped; nothing to ask")
        self._past_first_ask = True
        unit = np.asarray(self._ask_unit(int(n)), dtype=float)
        if unit.shape != (n, self.dim):
            raise RuntimeError(
                f"{type(self).__name__}._ask_unit returned shape {unit.shape}, "
                f"expected {(n, self.dim)}"
            )
        unit = np.clip(unit, 0.0, 1.0)
        self._asked.extend(u.copy() for u in unit)
        del self._asked[: max(0, len(self._asked) - ASKED_MEMORY)]
        return self.to_physical(unit)

    def tell(self, X, outcomes: Sequence[Outcome]) -> None:
        outcomes = list(outcomes)
        if not outcomes and np.size(X) == 0:
            raise ValueError(
                f"tell: X={X!r:.40} and no outcomes: expected at least one point and its "
                "outcome (ask(n) asks n >= 1)"
            )
        X = self._check_points(X)
        if len(outcomes) != X.shape[0]:
            raise ValueError(f"tell: {X.shape[0]} points but {len(outcomes)} outcomes")
        for i, o in enumerate(outcomes):
            if not isinstance(o, Outcome):
                raise TypeError(f"tell: outcomes[{i}] must be a hybrid.Outcome, got {o!r}")
        U, matched = self._asked_units(X)
        self._tell_unit(U, outcomes)
        for j in sorted(matched, reverse=True):
            del self._asked[j]
        for x, o in zip(X, outcomes):
            if o.success and (self._best is None or o.reward > self._best[1]):
                self._best = (x.copy(), o.reward)
        self.n_told += len(outcomes)

    @property
    def best(self) -> tuple[np.ndarray, float] | None:
        """(x, reward) of the best evaluated success, or None."""
        if self._best is None:
            return None
        return self._best[0].copy(), self._best[1]

    def recommend(self) -> np.ndarray | None:
        """The optimizer's own recommendation; by default the best evaluated success."""
        best = self.best
        return None if best is None else best[0]

    def recommendations(self, k: int) -> np.ndarray:
        """Up to k candidate recommendations as rows, the optimizer's choice first (the first
        row is ``recommend()``); by default ``recommend()`` alone. For a caller that can test
        candidates, e.g. under perturbations, before it trusts one."""
        checks.integer("k", k, 1)
        rec = self.recommend()
        return np.empty((0, self.dim)) if rec is None else np.asarray(rec, dtype=float)[None]

    @property
    def stopped(self) -> bool:
        return False

    def status(self) -> dict:
        """Plain scalars describing the current state; at least ``phase``."""
        return {"phase": self.name or type(self).__name__}

    def state_dict(self) -> dict:
        """JSON-serialisable state; ``hybrid.restore`` continues exactly from it."""
        best = None if self._best is None else [self._best[0].tolist(), self._best[1]]
        return {
            "name": self.name,
            "bounds": self.bounds.tolist(),
            "seed": self.seed,
            "options": self.options(),
            "n_told": self.n_told,
            "best": best,
            "plan": {"budget": self.planned_budget, "batch_size": self.planned_batch_size},
            "asked": [u.tolist() for u in self._asked],
            "state": self._state(),
        }

    def load_state_dict(self, state: Mapping) -> None:
        """Load ``state_dict()`` output; a malformed field raises ValueError naming it.

        Every field is validated before anything is loaded, and the plan is restored before
        ``_load_state`` runs: an optimizer whose state is a replay (``HandleOptimizer``) rebuilds
        its library from the plan, as the original did at its first ask. A load that fails
        puts the plan back and sets neither ``best``, ``n_told`` nor the asked points (the
        subclass's own state may be partly replaced: discard such an optimizer, as ``restore``
        does)."""
        if not isinstance(state, Mapping):
            raise ValueError(f"state must be a mapping, got {type(state).__name__}")
        missing = [k for k in ("n_told", "best", "state") if k not in state]
        if missing:
            raise ValueError(f"state: missing field(s) {missing}")
        n_told = state["n_told"]
        if type(n_told) is not int or n_told < 0:
            raise ValueError(f"state n_told={n_told!r}: expected an int >= 0")
        best = self._checked_best(state["best"])
        if not isinstance(state["state"], Mapping):
            raise ValueError(f"state.state must be a mapping, got {type(state['state']).__name__}")
        plan = state.get("plan") or {}
        if not isinstance(plan, Mapping):
            raise ValueError(f"state plan={plan!r}: expected a mapping")
        asked = state.get("asked", [])
        if not isinstance(asked, list) or any(
            not isinstance(u, list)
            or len(u) != self.dim
            or any(type(v) not in (int, float) or not math.isfinite(v) for v in u)
            for u in asked
        ):
            raise ValueError(
                f"state asked: expected a list of points with {self.dim} finite numbers"
            )
        previous_plan = (self.planned_budget, self.planned_batch_size)
        previous_past_first_ask, self._past_first_ask = self._past_first_ask, False
        try:
            self.configure(budget=plan.get("budget"), batch_size=plan.get("batch_size"))
        except ValueError as exc:
            self._past_first_ask = previous_past_first_ask
            raise ValueError(f"state plan={dict(plan)!r}: {exc}") from None
        try:
            self._load_state(state["state"])
        except BaseException as exc:
            self.planned_budget, self.planned_batch_size = previous_plan
            self._past_first_ask = previous_past_first_ask
            if isinstance(exc, KeyError):
                raise ValueError(f"state.state: field {exc} is missing") from None
            if isinstance(exc, (TypeError, AttributeError, IndexError)):
                raise ValueError(
                    f"state.state is malformed ({type(exc).__name__}: {exc})"
                ) from None
            raise
        self._best, self.n_told = best, n_told
        self._asked = [np.asarray(u, dtype=float) for u in asked]
        self._past_first_ask = bool(asked) or n_told > 0  # a state with trials is past its first

    def _checked_best(self, best) -> tuple[np.ndarray, float] | None:
        if best is None:
            return None
        ok = (
            isinstance(best, (list, tuple))
            and len(best) == 2
            and isinstance(best[0], (list, tuple))
            and len(best[0]) == self.dim
            and all(type(v) in (int, float) for v in best[0])
            and type(best[1]) in (int, float)
        )
        if not ok:
            raise ValueError(
                f"state best={best!r}: expected None or [x ({self.dim} numbers), reward]"
            )
        x, reward = np.asarray(best[0], dtype=float), float(best[1])
        if not (np.all(np.isfinite(x)) and math.isfinite(reward)):
            raise ValueError(f"state best={best!r}: x and reward must be finite")
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        tol = 1e-9 * (hi - lo)
        if np.any(x < lo - tol) or np.any(x > hi + tol):
            raise ValueError(f"state best x={best[0]!r} lies outside the bounds")
        return x, reward

    def map_weights(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(success map neurons, failure map neurons) in the unit box, for an optimizer that
        learns success and failure maps; None otherwise."""
        return None

    def options(self) -> dict:
        """The options this optimizer was made with (JSON-serialisable)."""
        config = getattr(self, "config", None)
        return declaration.as_json(config) if is_dataclass(config) else {}

    # ----- units -------------------------------------------------------------------------------
    def to_unit(self, X) -> np.ndarray:
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        return np.clip((np.asarray(X, dtype=float) - lo) / (hi - lo), 0.0, 1.0)

    def to_physical(self, U) -> np.ndarray:
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        return lo + np.asarray(U, dtype=float) * (hi - lo)

    def _asked_units(self, X: np.ndarray) -> tuple[np.ndarray, list[int]]:
        """Unit points for told physical points X: the asked ones where X matches an asked,
        untold point (exactly, else within 1e-9 of the bound widths), ``to_unit`` elsewhere;
        and the indices into ``self._asked`` used (nothing is changed here)."""
        U = self.to_unit(X)
        if not self._asked:
            return U, []
        asked = np.array(self._asked)
        P = self.to_physical(asked)
        tol = 1e-9 * (self.bounds[:, 1] - self.bounds[:, 0])
        free = np.ones(len(asked), dtype=bool)
        used = []
        for i, x in enumerate(X):
            exact = free & np.all(P == x, axis=1)
            near = exact if exact.any() else free & np.all(np.abs(P - x) <= tol, axis=1)
            hits = np.flatnonzero(near)
            if hits.size:
                j = int(hits[0])
                U[i], free[j] = asked[j], False
                used.append(j)
        return U, used

    def _check_points(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.dim:
            raise ValueError(f"tell: X must have shape (n, {self.dim}), got {X.shape}")
        if not np.all(np.isfinite(X)):
            raise ValueError("tell: X holds NaN or infinite values")
        lo, hi = self.bounds[:, 0], self.bounds[:, 1]
        tol = 1e-9 * (hi - lo)
        outside = np.argwhere((X < lo - tol) | (X > hi + tol))
        if outside.size:
            i, j = outside[0]
            raise ValueError(
                f"tell: X[{i}, {j}] = {X[i, j]!r} is outside the bounds [{lo[j]}, {hi[j]}]"
            )
        return X

    # ----- what subclasses implement ----------------------------------------------------------
    @abstractmethod
    def _ask_unit(self, n: int) -> np.ndarray:
        """n points in [0, 1]^dim."""

    @abstractmethod
    def _tell_unit(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        """Learn from points in [0, 1]^dim and their outcomes."""

    @abstractmethod
    def _state(self) -> dict:
        """The subclass's own JSON-serialisable state (RNG included)."""

    @abstractmethod
    def _load_state(self, state: Mapping) -> None:
        """Inverse of ``_state``."""


def rng_state(rng: np.random.Generator) -> dict:
    """A numpy Generator's state as JSON-serialisable data."""
    return rng.bit_generator.state


BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


def rng_from_state(state: Mapping) -> np.random.Generator:
    """The Generator of ``rng_state``; a malformed state raises ValueError (nothing else runs)."""
    name = state.get("bit_generator") if isinstance(state, Mapping) else None
    if name not in BIT_GENERATORS:
        raise ValueError(
            f"RNG state: bit_generator {name!r}; expected one of {list(BIT_GENERATORS)}"
        )
    bit_generator = getattr(np.random, name)()
    try:
        bit_generator.state = dict(state)
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise ValueError(f"RNG state for {name} is malformed ({exc})") from None
    return np.random.Generator(bit_generator)
