"""Typed, validated configuration of a Kohonen map."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from ._validation import check_choice, check_finite, check_positive_int

DECAYS = ("inverse", "exponential", "linear")
NEIGHBOURHOODS = ("gaussian", "bubble")
INITS = ("uniform", "grid")


@dataclass(frozen=True)
class SOMConfig:
    """Learning schedule and neighbourhood of eq. (4).

    Both the learning rate gamma(k) and the neighbourhood radius sigma(k) decay with the update
    index k as ``final + (initial - final) * f(k / decay_steps)`` with the decay ``f`` chosen by
    name: "inverse" 1 / (1 + x) (with final 0 this is gamma0 / (1 + k/T)), "exponential" exp(-x),
    "linear" max(0, 1 - x) (reaches ``final`` at k = decay_steps).

    radius=None means half the largest grid side (and at least ``radius_final``).
    """

    learning_rate: float = 0.5
    learning_rate_final: float = 0.0
    radius: float | None = None
    radius_final: float = 0.5
    decay: str = "inverse"
    decay_steps: float = 100.0
    neighbourhood: str = "gaussian"
    history: int = 1000  # displacements kept for ``converged``

    def __post_init__(self) -> None:
        self._validate()
        for name in ("learning_rate", "learning_rate_final", "radius_final", "decay_steps"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.radius is not None:
            object.__setattr__(self, "radius", float(self.radius))

    def _validate(self) -> None:
        lr = check_finite("learning_rate", self.learning_rate, 0.0, 1.0, low_open=True)
        lr_final = check_finite("learning_rate_final", self.learning_rate_final)
        if not 0.0 <= lr_final <= lr:
            raise ValueError(
                f"learning_rate_final={lr_final!r} must be in [0, learning_rate={lr!r}]"
            )
        radius_final = check_finite("radius_final", self.radius_final, 0.0, low_open=True)
        if self.radius is not None:
            radius = check_finite("radius", self.radius)
            if radius < radius_final:
                raise ValueError(f"radius={radius!r} must be >= radius_final={radius_final!r}")
        check_finite("decay_steps", self.decay_steps, 0.0, low_open=True)
        check_choice("decay", self.decay, DECAYS)
        check_choice("neighbourhood", self.neighbourhood, NEIGHBOURHOODS)
        check_positive_int("history", self.history)

    def initial_radius(self, shape: tuple[int, ...]) -> float:
        if self.radius is not None:
            return self.radius
        return max(self.radius_final, max(shape) / 2.0)

    def to_dict(self) -> dict:
        return {**asdict(self), "history": int(self.history)}

    @classmethod
    def from_dict(cls, d: dict) -> "SOMConfig":
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(
                f"unknown SOMConfig fields {sorted(unknown)}; "
                f"expected a subset of {sorted(cls.__dataclass_fields__)}"
            )
        return cls(**d)
