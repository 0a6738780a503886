"""Open-loop runs of the network and rhythm measurements (frequency, phase) on its outputs."""

from __future__ import annotations

import math
from typing import Callable, Optional

import numpy as np

from cpg.config import N_JOINTS, CPGConfig
from cpg.network import CPGNetwork
from cpg.sensors import NO_FEEDBACK, Sensors


def simulate(
    config: CPGConfig,
    duration: float,
    dt: float,
    sensors: Optional[Callable[[float], Sensors]] = None,
    V0=None,
    q0=None,
) -> np.ndarray:
    """Commands (n_steps, 12) of a fresh network run for `duration` s at control step dt.

    sensors: optional callable t -> Sensors (default: no feedback).
    """
    net = CPGNetwork(config)
    net.reset(V0, q0)
    n = int(round(duration / dt))
    out = np.empty((n, N_JOINTS))
    for i in range(n):
        out[i] = net.step(dt, NO_FEEDBACK if sensors is None else sensors(i * dt))
    return out


def _spectrum(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, float)
    return np.fft.rfft((x - x.mean()) * np.hanning(len(x)))


def dominant_frequency(x: np.ndarray, dt: float) -> float:
    """Frequency (Hz) of the largest non-DC spectral peak, refined by parabolic interpolation."""
    mag = np.abs(_spectrum(x))
    if len(mag) < 4 or not np.any(mag[1:] > 0):
        return 0.0
    k = int(np.argmax(mag[1:-1])) + 1
    a, b, c = mag[k - 1], mag[k], mag[k + 1]
    denom = a - 2 * b + c
    shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
    return float((k + shift) / (len(x) * dt))


def phase_lag_deg(reference: np.ndarray, signal: np.ndarray) -> float:
    """How far `signal` lags `reference` at the reference's dominant frequency, in [0, 360)."""
    fr, fs = _spectrum(reference), _spectrum(signal)
    k = int(np.argmax(np.abs(fr[1:]))) + 1
    return float(math.degrees(np.angle(fr[k] / fs[k])) % 360.0)
