"""A Kohonen self-organising map on a rectangular grid with weights in Omega = [0, 1]^dim."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ._validation import as_vectors, check_choice, check_finite, check_positive_int
from .config import INITS, SOMConfig
from .schedules import decayed, neighbourhood

# Bound on the (chunk, n_neurons) distance block of a batch query: 2**21 float64 = 16 MiB.
_MAX_BLOCK_ELEMENTS = 2**21


class SOM:
    """Kohonen map of ``prod(shape)`` neurons whose weights live in the unit box [0, 1]^dim.

    Neuron ``i`` sits at integer grid coordinates ``grid[i]`` (C order over ``shape``) and has the
    weight vector ``weights[i]``. ``init`` is "uniform" (uniform random in the box, from ``seed``)
    or "grid" (neurons at the cell centres of a regular spread over the box: grid axis j spans
    space dimension j, further dimensions sit at 0.5; needs len(shape) <= dim).
    """

    def __init__(
        self,
        shape: Sequence[int],
        dim: int,
        seed: int = 0,
        init: str = "uniform",
        config: SOMConfig | None = None,
    ) -> None:
        self.shape = _check_shape(shape)
        self.dim = check_positive_int("dim", dim)
        self.seed = _check_seed(seed)
        self.init = check_choice("init", init, INITS)
        if config is None:
            config = SOMConfig()
        if not isinstance(config, SOMConfig):
            raise ValueError(f"config={config!r} must be a SOMConfig")
        self.config = config
        grid = np.indices(self.shape).reshape(len(self.shape), -1).T.astype(np.int64)
        grid.flags.writeable = False
        self.grid = grid
        self._weights = _initial_weights(self.init, self.shape, grid, self.dim, self.seed)
        self.steps = 0
        self._displacements: list[float] = []

    # ------------------------------------------------------------------ queries, eqs. (1)-(2)
    @property
    def weights(self) -> np.ndarray:
        """(n_neurons, dim) weights, a read-only view; assign a whole array to replace them."""
        view = self._weights.view()
        view.flags.writeable = False
        return view

    @weights.setter
    def weights(self, value: object) -> None:
        array = np.array(value, dtype=np.float64)
        if array.shape != self._weights.shape:
            raise ValueError(f"weights have shape {array.shape}; expected {self._weights.shape}")
        self._weights = as_vectors("weights", array, self.dim)[0]

    @property
    def n_neurons(self) -> int:
        return self.grid.shape[0]

    @property
    def displacements(self) -> np.ndarray:
        """The most recent displacements (at most ``config.history``), oldest first."""
        return np.array(self._displacements, dtype=np.float64)

    def winner(self, v: object) -> int | np.ndarray:
        """Index of the neuron closest to v, eqs. (1)-(2): an int for (dim,), (M,) ints for (M, dim)."""
        winners, _, single = self._query(v)
        return int(winners[0]) if single else winners

    def distance(self, v: object) -> float | np.ndarray:
        """Minimal Euclidean distance from v to the map, eq. (2): float or (M,) floats."""
        _, dists, single = self._query(v)
        return float(dists[0]) if single else dists

    def winner_distance(self, v: object) -> tuple[int, float] | tuple[np.ndarray, np.ndarray]:
        """Both ``winner(v)`` and ``distance(v)`` from one pass over the neurons."""
        winners, dists, single = self._query(v)
        if single:
            return int(winners[0]), float(dists[0])
        return winners, dists

    def quantization_error(self, data: object) -> float:
        """Mean distance of the data vectors (M, dim) to their winners."""
        _, dists, _ = self._query(data)
        if dists.size == 0:
            raise ValueError("quantization_error needs at least one data vector")
        return float(dists.mean())

    def _query(self, v: object) -> tuple[np.ndarray, np.ndarray, bool]:
        vectors, single = as_vectors("v", v, self.dim)
        winners, dists = nearest_neurons(vectors, self._weights)
        return winners, dists, single

    # ------------------------------------------------------------------ learning, eq. (4)
    def learning_rate(self, step: int | None = None) -> float:
        """gamma(k) of eq. (4) at update index k (default: the next update)."""
        k = self.steps if step is None else step
        c = self.config
        return decayed(c.learning_rate, c.learning_rate_final, c.decay, k, c.decay_steps)

    def radius(self, step: int | None = None) -> float:
        """Neighbourhood radius sigma(k) on the grid at update index k (default: the next update)."""
        k = self.steps if step is None else step
        c = self.config
        return decayed(c.initial_radius(self.shape), c.radius_final, c.decay, k, c.decay_steps)

    def update(self, v: object, reward: float = 1.0) -> float:
        """Learn one vector v (dim,) with reward rho >= 0; return the displacement.

        Eq. (4): w_i(k+1) = w_i(k) + gamma(k) * h_ci(k) * rho(k) * [v(k) - w_i(k)].
        Project reading of eq. (4): the per-neuron step coefficient gamma * h_ci * rho is capped
        at 1, so a neuron moves at most onto v (a convex combination of w_i and v) and the weights
        stay inside the box even for rho > 1 (the paper's rho_max = 2.5).
        The displacement is the sum over neurons of the squared weight changes (Sec. II-C).
        """
        vectors, single = as_vectors("v", v, self.dim)
        if not single:
            raise ValueError(f"update takes one vector of shape ({self.dim},), got {np.shape(v)}")
        rho = check_finite("reward", reward, 0.0)  # rho of eq. (5) is in [rho_min, rho_max]
        vector = vectors[0]
        old = self._weights
        winner = int(nearest_neurons(vectors, old)[0][0])  # eqs. (1)-(2)
        grid_sq_dist = np.sum((self.grid - self.grid[winner]) ** 2, axis=1).astype(np.float64)
        h = neighbourhood(self.config.neighbourhood, grid_sq_dist, self.radius())
        coefficient = np.minimum(self.learning_rate() * h * rho, 1.0)  # capped, see docstring
        delta = coefficient[:, np.newaxis] * (vector - old)  # eq. (4)
        new = np.clip(old + delta, 0.0, 1.0)  # guards last-ulp rounding only
        displacement = float(np.sum((new - old) ** 2))
        self._weights = new
        self.steps += 1
        self._record(displacement)
        return displacement

    def _record(self, displacement: float) -> None:
        self._displacements.append(displacement)
        excess = len(self._displacements) - self.config.history
        if excess > 0:
            del self._displacements[:excess]

    def converged(self, window: int = 20, tol: float = 1e-4) -> bool:
        """True when each of the last ``window`` updates displaced the map by less than ``tol``.

        The paper's criterion (Sec. II-C): a new vector no longer causes a marked displacement.
        False until ``window`` updates have been made.
        """
        window = check_positive_int("window", window)
        if window > self.config.history:
            raise ValueError(
                f"window={window} exceeds the displacement history kept ({self.config.history})"
            )
        tol = check_finite("tol", tol, 0.0, low_open=True)
        if len(self._displacements) < window:
            return False
        return max(self._displacements[-window:]) < tol

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict:
        """JSON-serialisable state (lists, not arrays); float64 survives JSON exactly via repr."""
        return {
            "shape": list(self.shape),
            "dim": self.dim,
            "seed": self.seed,
            "init": self.init,
            "config": self.config.to_dict(),
            "weights": self.weights.tolist(),
            "steps": self.steps,
            "displacements": list(self._displacements),
        }

    @classmethod
    def from_state_dict(cls, d: dict) -> "SOM":
        """Rebuild a map from ``state_dict()`` output; lists or numpy arrays are accepted."""
        missing = {"shape", "dim", "weights", "steps"} - set(d)
        if missing:
            raise ValueError(f"SOM state is missing keys {sorted(missing)}")
        if not isinstance(d.get("config", {}), Mapping):
            raise ValueError(f"SOM state config={d['config']!r}: expected a dict")
        if not isinstance(d["shape"], (list, tuple, np.ndarray)):
            raise ValueError(f"SOM state shape={d['shape']!r}: expected a list of ints")
        if not isinstance(d.get("displacements", []), (list, tuple, np.ndarray)):
            raise ValueError(f"SOM state displacements={d['displacements']!r}: expected a list")
        config = SOMConfig.from_dict(dict(d.get("config", {})))
        som = cls(
            tuple(check_positive_int("SOM state shape", s) for s in d["shape"]),
            check_positive_int("SOM state dim", d["dim"]),
            seed=_check_seed(d.get("seed", 0)),
            init=d.get("init", "uniform"),
            config=config,
        )
        som.weights = d["weights"]
        steps = d["steps"]
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ValueError(f"state steps={steps!r} must be an integer >= 0")
        som.steps = int(steps)
        for value in d.get("displacements", []):
            som._record(check_finite("state displacement", value))
        return som

    def load_state_dict(self, d: dict) -> None:
        """Become the map of ``state_dict()`` output ``d`` (validated as ``from_state_dict``)."""
        self.__dict__.update(type(self).from_state_dict(d).__dict__)

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.grid.flags.writeable = False  # pickle does not keep the read-only flag

    def __repr__(self) -> str:
        return (
            f"SOM(shape={self.shape}, dim={self.dim}, seed={self.seed}, init={self.init!r}, "
            f"steps={self.steps})"
        )


def nearest_neurons(vectors: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Winners and distances of (M, dim) vectors against (N, dim) weights, eqs. (1)-(2).

    The winner comes from the expansion ||v||^2 - 2 v.w + ||w||^2 (||v||^2 is constant per row,
    so it is left out of the argmin); the distance is then recomputed exactly as ||v - w_c||,
    which avoids the expansion's cancellation error near zero. M is processed in chunks so the
    (chunk, N) block stays under _MAX_BLOCK_ELEMENTS. Neurons at equal distance (up to rounding)
    may win either way, and a one-row query may break such a tie differently from a batch.
    """
    m = vectors.shape[0]
    winners = np.empty(m, dtype=np.int64)
    dists = np.empty(m, dtype=np.float64)
    sq_norm_w = np.einsum("ij,ij->i", weights, weights)
    chunk = max(1, _MAX_BLOCK_ELEMENTS // max(1, weights.shape[0]))
    for start in range(0, m, chunk):
        rows = slice(start, start + chunk)
        block = vectors[rows]
        partial = block @ weights.T
        partial *= -2.0
        partial += sq_norm_w
        winners[rows] = np.argmin(partial, axis=1)
        diff = block - weights[winners[rows]]
        dists[rows] = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    return winners, dists


def _check_shape(shape: object) -> tuple[int, ...]:
    try:
        dims = tuple(shape)  # type: ignore[arg-type]
    except TypeError as exc:
        raise ValueError(f"shape={shape!r} must be a sequence of positive integers") from exc
    if not dims or any(
        isinstance(s, bool) or not isinstance(s, (int, np.integer)) or s < 1 for s in dims
    ):
        raise ValueError(f"shape={shape!r} must be a non-empty sequence of positive integers")
    return tuple(int(s) for s in dims)


def _check_seed(seed: object) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r} must be an integer >= 0")
    return int(seed)


def _initial_weights(
    init: str, shape: tuple[int, ...], grid: np.ndarray, dim: int, seed: int
) -> np.ndarray:
    n = grid.shape[0]
    if init == "uniform":
        return np.random.default_rng(seed).uniform(0.0, 1.0, size=(n, dim))
    if len(shape) > dim:
        raise ValueError(
            f'init="grid" needs len(shape) <= dim, got shape={shape} and dim={dim}; use "uniform"'
        )
    weights = np.full((n, dim), 0.5)
    weights[:, : len(shape)] = (grid + 0.5) / np.asarray(shape, dtype=np.float64)
    return weights
