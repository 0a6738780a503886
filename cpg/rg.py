"""Rowat-Selverston rhythm-generator neuron, eqs. (7)-(8) of the paper, and its integrator.

tau_m dV/dt = -(fast(V, sigma_f) + q - i_inj - I_syn)        eq. (7)
tau_s dq/dt = -q + q_inf(V)                                  eq. (8)
fast(V, sigma_f) = V - A_f tanh((sigma_f / A_f) V),  q_inf(V) = sigma_s (V - E_s)

Integration scheme (semi-implicit exponential Euler, one substep h):
  V+ = V e^{-h/tau_m} + (1 - e^{-h/tau_m}) (A_f tanh(sigma_f V / A_f) - q + i_inj + I_syn)
  q+ = q_inf(V+) + (q - q_inf(V+)) e^{-h/tau_s}
The leak (-V) is integrated exactly, and q is updated with the *new* V (Gauss-Seidel order).
Why it is stable: A_f tanh(.) and the synaptic current W tanh(V) are bounded whatever V is, so
they act as a bounded input to the linear map
    [V, q]+ = M [V, q],  M = [[dm, -gm], [gs sigma_s dm, ds - gs sigma_s gm]],
    dm = e^{-h/tau_m}, gm = 1 - dm, ds = e^{-h/tau_s}, gs = 1 - ds.
det M = dm ds < 1 and trace M < 1 + det M always; the remaining Jury condition
trace M > -(1 + det M) is `linear_part_stable` below: gm gs sigma_s < (1 + dm)(1 + ds). It holds for
every substep h <= 0.01 s with the default time constants up to sigma_s ~ 2 000 (the learners use
<= 14), and `CPGConfig` refuses parameters that violate it. A Schur-stable linear map driven by
a bounded input has bounded states: V and q stay bounded for any parameters that pass validation
and any sensor input (sensors enter only the PF/MN sigmoids). The remaining error is
in accuracy (first order; < 1 % in frequency at h = 1/480 s), kept small by splitting a control
step dt into ceil(dt / max_substep) equal substeps. `CPGNetwork` applies exactly this substep to
all 24 neurons at once as one affine map (see CPGNetwork._substep_operator).
"""

from __future__ import annotations

import math

import numpy as np


def linear_part_stable(h: float, tau_m: float, tau_s: float, sigma_s: float) -> bool:
    """Jury criterion of the scheme's linear part (see the module docstring)."""
    dm, ds = math.exp(-h / tau_m), math.exp(-h / tau_s)
    return (1.0 - dm) * (1.0 - ds) * sigma_s < (1.0 + dm) * (1.0 + ds)


def n_substeps(dt: float, max_substep: float) -> int:
    """Number of equal substeps so that each is at most max_substep."""
    return max(1, int(math.ceil(dt / max_substep - 1e-9)))


def simulate_single(
    sigma_s: float,
    sigma_f: float,
    V0: float,
    q0: float,
    duration: float,
    dt: float,
    tau_m: float = 0.05,
    tau_s: float = 1.0,
    A_f: float = 1.0,
    E_s: float = 0.0,
    i_inj: float = 0.0,
) -> np.ndarray:
    """Trajectory V(t) of an uncoupled neuron, sampled every dt (same scheme as the network)."""
    n = int(round(duration / dt))
    decay_m = math.exp(-dt / tau_m)
    decay_s = math.exp(-dt / tau_s)
    gm, gs = 1.0 - decay_m, 1.0 - decay_s
    k = sigma_f / A_f
    V, q = float(V0), float(q0)
    out = np.empty(n)
    tanh = math.tanh
    for i in range(n):
        V = V * decay_m + gm * (A_f * tanh(k * V) - q + i_inj)
        q = q * decay_s + gs * sigma_s * (V - E_s)
        out[i] = V
    return out
