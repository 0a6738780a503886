"""A base for adapters of ask/tell libraries that hand out trial handles (Optuna, Nevergrad, ...).

A library such as Optuna (``study.ask()`` -> a trial) or Nevergrad (``optimizer.ask()`` -> a
candidate) must be told each result with the handle it gave out. ``HandleOptimizer`` does the
bookkeeping so an adapter is three methods::

    class MyLib(HandleOptimizer):
        def _new_library(self):                    # build it, seeded from self.library_seed
            ...                                    # (self.planned_budget, self.batch_size known)
        def _library_ask(self, library):           # one point in [0, 1]^dim and its handle
            return handle, point
        def _library_tell(self, library, handle, score):  # score: higher is better
            ...

* Asks get consecutive ids; the pending handles are kept by id, and ``tell`` matches each told
  point with the pending ask it equals (the base ``Optimizer`` hands over the exact asked unit
  points; a point within ``MATCH_TOLERANCE`` matches too), in any order. A point that was not
  asked, or was told already, is refused with a ValueError before anything is told.
* Outcomes reach the library as ``self.score(outcome)``, by default ``hybrid.scores.rank_score``
  (every success above every failure, whatever the reward scales). Override ``score`` to change.
* The library is built at the first ask, so ``configure(budget=, batch_size=)`` can size it;
  ``self.batch_size`` is the planned batch size, else the size of the first ask.
* State as JSON data by replay: the state holds every asked point and the sequence of asks and
  tells (ids and scores). Loading it builds a fresh library from the seed and replays the same
  calls in the same order, checking that every re-asked point equals the stored one (a library
  that is not deterministic for a fixed seed is reported, not silently continued). Pending asks
  survive: their handles are re-created by the replay. Loading costs one replay of the run.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any, Mapping

import numpy as np

from .base import Optimizer, Outcome
from .scores import rank_score

MATCH_TOLERANCE = 1e-9  # in unit-box coordinates


def library_seed(seed: int) -> int:
    """A library seed in [0, 2**32) derived from the optimizer's seed (numpy's RandomState and
    Optuna's samplers take 32-bit seeds; distinct seeds stay distinct in practice)."""
    return int(np.random.SeedSequence(int(seed)).generate_state(1)[0])


class HandleOptimizer(Optimizer):
    """Optimizer over a handle-based ask/tell library; see the module docstring."""

    def __init__(self, bounds, seed: int = 0, **options):
        super().__init__(bounds, seed, **options)
        self.library_seed = library_seed(self.seed)
        self._reset()

    def _reset(self) -> None:
        self._library = None
        self.batch_size: int | None = None
        self._points: list[np.ndarray] = []  # every asked point, by ask id
        self._pending: dict[int, Any] = {}  # ask id -> handle, for asks not yet told
        self._events: list[list] = []  # ["ask", n] | ["tell", [ids], [scores]]

    # ----- what an adapter implements -----------------------------------------------------------
    @abstractmethod
    def _new_library(self) -> Any:
        """A fresh library optimizer over [0, 1]^dim seeded from ``self.library_seed``."""

    @abstractmethod
    def _library_ask(self, library) -> tuple[Any, Any]:
        """(handle, point in [0, 1]^dim) of one new ask."""

    @abstractmethod
    def _library_tell(self, library, handle, score: float) -> None:
        """Tell the library the score (higher is better) of the ask behind ``handle``."""

    def score(self, outcome: Outcome) -> float:
        """The number the library learns from (higher is better); see ``hybrid.scores``."""
        return rank_score(outcome)

    # ----- the Optimizer hooks ------------------------------------------------------------------
    @property
    def library(self):
        """The library optimizer (None before the first ask)."""
        return self._library

    def _build(self, n_first: int) -> None:
        self.batch_size = self.planned_batch_size or n_first
        self._library = self._new_library()

    def _ask_unit(self, n: int) -> np.ndarray:
        if self._library is None:
            self._build(n)
        points = []
        try:
            for _ in range(n):
                points.append(self._ask_one())
        finally:  # a library that raised mid-batch: the asks it answered stay replayable
            if points:
                self._events.append(["ask", len(points)])
        return np.array(points)

    def _ask_one(self) -> np.ndarray:
        handle, point = self._library_ask(self._library)
        point = np.clip(np.asarray(point, dtype=float).reshape(self.dim), 0.0, 1.0)
        self._pending[len(self._points)] = handle
        self._points.append(point)
        return point

    def _match(self, U: np.ndarray) -> list[int]:
        """The pending ask id of each told point, or a ValueError naming the first stray one."""
        free = list(self._pending)
        ids = []
        for i, u in enumerate(U):
            hit = next((k for k in free if np.array_equal(self._points[k], u)), None)
            if hit is None:
                hit = next(
                    (
                        k
                        for k in free
                        if np.allclose(self._points[k], u, rtol=0.0, atol=MATCH_TOLERANCE)
                    ),
                    None,
                )
            if hit is None:
                raise ValueError(
                    f"tell: point {i} is not a pending ask of {self.name!r} (not "
                    f"asked, or told already); it learns only from the points it "
                    f"asked ({len(self._pending)} pending)"
                )
            free.remove(hit)
            ids.append(hit)
        return ids

    def _tell_unit(self, U: np.ndarray, outcomes: list[Outcome]) -> None:
        ids = self._match(U)
        scores = [float(self.score(o)) for o in outcomes]
        bad = [s for s in scores if not np.isfinite(s)]
        if bad:
            raise ValueError(
                f"{type(self).__name__}.score returned {bad[0]!r}; expected a finite number"
            )
        self._tell_ids(ids, scores)
        self._events.append(["tell", ids, scores])

    def _tell_ids(self, ids: list[int], scores: list[float]) -> None:
        for k, s in zip(ids, scores):
            self._library_tell(self._library, self._pending.pop(k), s)

    def status(self) -> dict:
        return {
            "phase": self.name or type(self).__name__,
            "asked": len(self._points),
            "pending": len(self._pending),
        }

    # ----- state by replay ----------------------------------------------------------------------
    def _state(self) -> dict:
        return {
            "batch_size": self.batch_size,
            "points": [p.tolist() for p in self._points],
            "events": [list(e) for e in self._events],
        }

    def _load_state(self, state: Mapping) -> None:
        self._reset()
        points = [np.asarray(p, dtype=float) for p in state["points"]]
        events = [list(e) for e in state["events"]]
        if not events:
            return
        self.batch_size = int(state["batch_size"])
        self._library = self._new_library()
        for event in events:
            if event[0] == "ask":
                for _ in range(int(event[1])):
                    k = len(self._points)
                    if k >= len(points) or not np.array_equal(self._ask_one(), points[k]):
                        raise RuntimeError(
                            f"{self.name!r}: replaying the state, ask {k} gave "
                            "another point than the stored one; the library is "
                            "not deterministic for a fixed seed (or its version "
                            "changed), so the state cannot be continued"
                        )
            elif event[0] == "tell":
                self._tell_ids([int(k) for k in event[1]], [float(s) for s in event[2]])
            else:
                raise ValueError(f"{self.name!r}: unknown event {event[0]!r} in the state")
        self._events = events
