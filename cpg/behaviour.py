"""Intrinsic behaviours of one RG neuron in the (sigma_s, sigma_f) plane (paper Fig. 6b).

Operational definitions (uncoupled neuron, eqs. (7)-(8), started from V0 in {-2, -0.2, 0.2, 2} A_f
with q0 = 0 and simulated for `duration` s):

- "oscillator": some start ends on a sustained limit cycle: over the last quarter of the run the
  peak-to-peak swing of V exceeds `amplitude_tol` A_f and has not shrunk below 80 % of the swing
  in the quarter before. Frequency: mean period between upward mean crossings, last half.
- "plateau": no oscillation and the starts settle at two (or more) distinct resting potentials
  (further apart than `amplitude_tol` A_f): the neuron is bistable and stays where it is pushed.
- "almost-oscillator": a single stable resting state that is a focus: perturbations decay as a
  damped oscillation (complex eigenvalues of the Jacobian at rest). Frequency: Im(lambda) / 2 pi.
- "quiescence": a single stable resting state that is a node: perturbations decay without
  oscillating (real eigenvalues). Frequency: None.

Measured (tau_m 0.05, tau_s 1, A_f 1): sigma_f <= 1 never oscillates (quiescence at small sigma_s,
almost-oscillator above); sigma_f >= 1.1 oscillates for large sigma_s and is a plateau for small
sigma_s. The linear instability of the rest state, sigma_s > sigma_f - 1, is sufficient but not
necessary: a relaxation cycle around three equilibria starts earlier (sigma_f 1.5: from sigma_s
~0.35; sigma_f 3: from ~1.2).
"""

from __future__ import annotations

import math
from typing import Optional, Tuple

import numpy as np

import checks
from cpg.rg import simulate_single

BEHAVIOURS = ("quiescence", "almost-oscillator", "oscillator", "plateau")
_STARTS = (-2.0, -0.2, 0.2, 2.0)


def classify_behaviour(
    sigma_s: float,
    sigma_f: float,
    *,
    tau_m: float = 0.05,
    tau_s: float = 1.0,
    A_f: float = 1.0,
    E_s: float = 0.0,
    i_inj: float = 0.0,
    duration: float = 30.0,
    dt: float = 1e-3,
    amplitude_tol: float = 0.05,
) -> Tuple[str, Optional[float]]:
    """(label, frequency_hz or None) of an uncoupled RG neuron; labels in BEHAVIOURS."""
    for name, value in (
        ("sigma_s", sigma_s),
        ("sigma_f", sigma_f),
        ("tau_m", tau_m),
        ("tau_s", tau_s),
        ("A_f", A_f),
        ("duration", duration),
        ("dt", dt),
    ):
        checks.number(name, value, 0.0)
    if min(tau_m, tau_s, A_f, dt) <= 0 or duration < 40 * dt:
        raise ValueError(
            "tau_m, tau_s, A_f and dt must be > 0 and duration >= 40 dt, got "
            f"tau_m={tau_m}, tau_s={tau_s}, A_f={A_f}, dt={dt}, duration={duration}"
        )
    rests = []
    for v0 in _STARTS:
        V = simulate_single(
            sigma_s,
            sigma_f,
            v0 * A_f,
            0.0,
            duration,
            dt,
            tau_m=tau_m,
            tau_s=tau_s,
            A_f=A_f,
            E_s=E_s,
            i_inj=i_inj,
        )
        if _sustained(V, amplitude_tol * A_f):
            return "oscillator", _crossing_frequency(V[len(V) // 2 :], dt)
        rests.append(V[-1])
    if max(rests) - min(rests) > amplitude_tol * A_f:
        return "plateau", None
    eig = _jacobian_eigenvalues(float(np.mean(rests)), sigma_s, sigma_f, tau_m, tau_s, A_f)
    if abs(eig[0].imag) > 1e-12:
        return "almost-oscillator", float(abs(eig[0].imag) / (2.0 * math.pi))
    return "quiescence", None


def _sustained(V: np.ndarray, tol: float) -> bool:
    quarter = len(V) // 4
    last, before = np.ptp(V[-quarter:]), np.ptp(V[-2 * quarter : -quarter])
    return bool(last > tol and last >= 0.8 * before)


def _crossing_frequency(V: np.ndarray, dt: float) -> Optional[float]:
    x = V - V.mean()
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if len(up) < 2:
        return None
    # linear interpolation of the crossing instants
    t = (up + x[up] / (x[up] - x[up + 1])) * dt
    return float((len(t) - 1) / (t[-1] - t[0]))


def _jacobian_eigenvalues(
    V: float, sigma_s: float, sigma_f: float, tau_m: float, tau_s: float, A_f: float
) -> np.ndarray:
    """Eigenvalues of eqs. (7)-(8) linearised at the resting potential V."""
    d_fast = 1.0 - sigma_f / math.cosh(sigma_f * V / A_f) ** 2
    J = np.array([[-d_fast / tau_m, -1.0 / tau_m], [sigma_s / tau_s, -1.0 / tau_s]])
    return np.linalg.eigvals(J)


def behaviour_map(sigma_s_values, sigma_f_values, **kwargs) -> Tuple[np.ndarray, np.ndarray]:
    """Fig. 6b as arrays: labels (len(sigma_f), len(sigma_s)) of str and frequencies (NaN = none).

    kwargs are passed to classify_behaviour (tau_m, tau_s, A_f, duration, ...).
    """
    s_values, f_values = list(sigma_s_values), list(sigma_f_values)
    labels = np.empty((len(f_values), len(s_values)), dtype=object)
    freqs = np.full(labels.shape, np.nan)
    for i, sigma_f in enumerate(f_values):
        for j, sigma_s in enumerate(s_values):
            label, freq = classify_behaviour(sigma_s, sigma_f, **kwargs)
            labels[i, j] = label
            if freq is not None:
                freqs[i, j] = freq
    return labels, freqs
