"""The learners' parameter spaces: the normalised box [0, 1]^d mapped to CPGConfig fields."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Tuple

import numpy as np

import checks
from cpg.config import JOINTS, CPGConfig


@dataclass(frozen=True)
class Dimension:
    """One learned parameter: `field` of CPGConfig, for the listed joints if it is per-joint."""

    name: str
    low: float
    high: float
    field: str
    joints: Tuple[str, ...] = ()

    def __post_init__(self) -> None:
        names = {f.name for f in fields(CPGConfig)}
        if self.field not in names:
            raise ValueError(
                f"unknown CPGConfig field {self.field!r}; expected one of {sorted(names)}"
            )
        for joint in self.joints:
            if joint not in JOINTS:
                raise ValueError(f"unknown joint {joint!r}; expected one of {list(JOINTS)}")
        checks.number(f"{self.name}.low", self.low)
        checks.number(f"{self.name}.high", self.high)
        if not self.low < self.high:
            raise ValueError(f"{self.name}: need finite low < high, got [{self.low}, {self.high}]")


@dataclass(frozen=True)
class ParameterSpace:
    """Named dimensions; u in [0, 1]^d maps linearly to physical values low + u (high - low)."""

    name: str
    dimensions: Tuple[Dimension, ...]

    @property
    def names(self) -> Tuple[str, ...]:
        return tuple(d.name for d in self.dimensions)

    @property
    def dim(self) -> int:
        return len(self.dimensions)

    @property
    def low(self) -> np.ndarray:
        return np.array([d.low for d in self.dimensions])

    @property
    def high(self) -> np.ndarray:
        return np.array([d.high for d in self.dimensions])

    @property
    def bounds(self) -> list:
        """[(low, high), ...] physical bounds, e.g. for hybrid.make(..., bounds=space.bounds)."""
        return [(d.low, d.high) for d in self.dimensions]

    def validate_unit(self, u) -> np.ndarray:
        arr = np.array(u, dtype=float)
        if arr.shape != (self.dim,):
            raise ValueError(
                f"{self.name}: u must have shape ({self.dim},) for {self.names}, "
                f"got shape {arr.shape}: {u!r}"
            )
        for name, value in zip(self.names, arr.tolist()):
            if not math.isfinite(value) or not (0.0 <= value <= 1.0):
                raise ValueError(
                    f"{self.name}: {name} = {value!r} is outside the normalised "
                    f"box [0, 1] (u = {arr.tolist()})"
                )
        return arr

    def to_physical(self, u) -> np.ndarray:
        u = self.validate_unit(u)
        return self.low + u * (self.high - self.low)

    def to_unit(self, x) -> np.ndarray:
        x = np.array(x, dtype=float)
        if x.shape != (self.dim,) or not np.all(np.isfinite(x)):
            raise ValueError(f"{self.name}: x must be {self.dim} finite values, got {x!r}")
        return self.validate_unit((x - self.low) / (self.high - self.low))

    def to_config(self, u, base: CPGConfig) -> CPGConfig:
        """base with this space's fields set from u (validated); other fields unchanged."""
        if not isinstance(base, CPGConfig):
            raise ValueError(f"base must be a CPGConfig, got {type(base).__name__}")
        config = base
        for dim, value in zip(self.dimensions, self.to_physical(u)):
            if dim.joints:
                values = {joint: float(value) for joint in dim.joints}
                config = config.with_joint_values(dim.field, **values)
            else:
                config = replace(config, **{dim.field: float(value)})
        return config


# The paper (§IV): motor-neuron gain in pitch, in roll, and sigma_s (the oscillation frequency).
# sigma_s 1.2-14 gives 0.50-2.54 Hz for the default coupled network (sigma_f 1.5, tau_s 1; the
# coupling slows the rhythm: a lone neuron runs at 0.68-2.6 Hz over the same range).
PAPER_SPACE = ParameterSpace(
    "paper",
    (
        Dimension("mn_gain_pitch", 0.2, 2.0, "mn_gain_pitch"),
        Dimension("mn_gain_roll", 0.0, 2.0, "mn_gain_roll"),
        Dimension("sigma_s", 1.2, 14.0, "sigma_s"),
    ),
)

# The report (§3.5.1.3): RG -> PF weights of hip roll, hip pitch, knee and ankle pitch (both legs).
REPORT_SPACE = ParameterSpace(
    "report",
    (
        Dimension("w_hip_roll", 0.0, 2.0, "rg_to_pf", ("l_hip_roll", "r_hip_roll")),
        Dimension("w_hip_pitch", 0.0, 2.0, "rg_to_pf", ("l_hip_pitch", "r_hip_pitch")),
        Dimension("w_knee", 0.0, 2.0, "rg_to_pf", ("l_knee", "r_knee")),
        Dimension("w_ankle_pitch", 0.0, 2.0, "rg_to_pf", ("l_ankle_pitch", "r_ankle_pitch")),
    ),
)

SPACES = {"paper": PAPER_SPACE, "report": REPORT_SPACE}


def get_space(name: str) -> ParameterSpace:
    """PAPER_SPACE or REPORT_SPACE by name."""
    if name not in SPACES:
        raise ValueError(f"unknown parameter space {name!r}; expected one of {sorted(SPACES)}")
    return SPACES[name]
