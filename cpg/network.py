"""The coupled three-layer CPG network (RG -> PF -> MN) with sensory neurons.

Per joint j, cells c in (F, E), neuron n = 2 j + c:
  RG:  eqs. (7)-(8) with the synaptic drive I_syn = W tanh(V)        (paper §III, Fig. 7)
  PF:  PF_n = sigmoid(pf_alpha (w_RG->PF[j] r_n + s_PF,n - pf_theta))  (report §2.1.2)
       r_n = V_n, or the slow current q_n (scaled) for joints with pf_source "q"
  MN:  MN_n = sigmoid(mn_alpha (PF_n + s_MN,n - mn_theta))             (report §2.1.3)
  activity_j = g_axis(j) (MN_F - MN_E),  g_axis = MN gain in pitch or in roll (paper §IV)
  command_j  = stance_j + flexion_sign_j (amplitude_j activity_j + ankle_offset_j)
Sensory terms s_PF (FF/FB, fall left/right) and s_MN (ES/FS, AS knee reflex): report §2.1.4.
Optional sway entrainment (CPGConfig.sway_entrainment_gain, default 0 = off): the lateral CoM
offset enters eq. (7) of the hip-roll RG neurons as an injected current (see sway_offset).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
from scipy.special import expit

import checks
from cpg.config import (
    ANKLE_PITCH_JOINTS,
    JOINTS,
    N_JOINTS,
    N_NEURONS,
    ROLL_JOINTS,
    CPGConfig,
    neuron_index,
    pf_mix_angle,
)
from cpg.rg import n_substeps
from cpg.sensors import NO_FEEDBACK, Sensors
from cpg.sensory import SensoryLayer


def coupling_matrix(config: CPGConfig) -> np.ndarray:
    """W[target, source] = sign * weight, summed over the wiring table."""
    W = np.zeros((N_NEURONS, N_NEURONS))
    for syn in config.wiring:
        W[neuron_index(*syn.target), neuron_index(*syn.source)] += syn.sign * syn.weight
    return W


def default_initial_state() -> tuple:
    """A fixed asymmetric start: left leg flexing, right leg extending, q at rest."""
    V = np.zeros(N_NEURONS)
    for joint in JOINTS:
        left = joint.startswith("l_")
        V[neuron_index(joint, "F")] = 0.5 if left else -0.5
        V[neuron_index(joint, "E")] = -0.5 if left else 0.5
    return V, np.zeros(N_NEURONS)


def sway_current_direction() -> np.ndarray:
    """(24,) unit currents per metre of leftward sway: +left hip roll F / -E, -right F / +E."""
    d = np.zeros(N_NEURONS)
    d[neuron_index("l_hip_roll", "F")], d[neuron_index("l_hip_roll", "E")] = 1.0, -1.0
    d[neuron_index("r_hip_roll", "F")], d[neuron_index("r_hip_roll", "E")] = -1.0, 1.0
    return d


def sway_offset(config: CPGConfig, s: Sensors) -> float:
    """The lateral CoM offset (m) the sway entrainment uses; 0 when off or not measured."""
    if config.sway_entrainment_gain == 0.0 or s.com_y is None:
        return 0.0
    y, half = s.com_y, config.sway_half_spacing_m
    if half > 0.0 and s.left_contact is not None and s.right_contact is not None:
        left, right = s.left_contact > 0.0, s.right_contact > 0.0
        if left and not right:
            y += half
        elif right and not left:
            y -= half
    return y


class CPGNetwork:
    """Rowat-Selverston CPG for 12 joints. `step(dt, sensors)` -> joint targets (12,) in rad."""

    def __init__(self, config: CPGConfig) -> None:
        if not isinstance(config, CPGConfig):
            raise ValueError(f"config must be a CPGConfig, got {type(config).__name__}")
        self.config = config
        c = config
        self._W = coupling_matrix(c)
        roll = np.array([j in ROLL_JOINTS for j in JOINTS])
        gain = np.where(roll, c.mn_gain_roll, c.mn_gain_pitch)
        self._gain = gain
        self._sign = np.asarray(c.flexion_sign, float)
        self._stance = np.asarray(c.stance, float)
        self._out_scale = self._sign * np.asarray(c.amplitude, float) * gain
        self._pf_w = np.vstack(self._pf_weights(c))  # rows: the weights on V and on q
        self._ankle_idx = [JOINTS.index(j) for j in ANKLE_PITCH_JOINTS]
        # Pre-allocated work arrays (step() allocates almost nothing).
        # _z = [V, q, tanh(kV), tanh(V)], the operand of the substep operator.
        n = N_NEURONS
        self._z = np.zeros(4 * n)
        z = self._z  # views, made once: slicing costs more than the arithmetic at this size
        self._z_V, self._z_state, self._z_nonlin = z[:n], z[: 2 * n], z[2 * n :]
        self._z_q = z[n : 2 * n]
        self._z_state_rows, self._z_nonlin_rows = z[: 2 * n].reshape(2, n), z[2 * n :].reshape(2, n)
        self._k_fast = c.sigma_f / c.A_f
        # [k, 1] per row: one multiply writes both tanh operands, kV and V (V * 1.0 is V exactly)
        self._nonlin_scale = np.array([[self._k_fast], [1.0]])
        self._mn_alpha = c.mn_alpha
        self._next = np.empty(2 * N_NEURONS)
        self._tmp = np.empty(N_NEURONS)
        self._pf_terms = np.empty((2, N_NEURONS))  # rows: w_V V and w_q q
        self._pf_terms_V, self._pf_terms_q = self._pf_terms
        self._sensory = SensoryLayer(c)
        self._s = np.zeros(2 * N_NEURONS)  # alpha (sensory - theta), see cpg.sensory
        self._s_pf, self._s_mn = self._s[:N_NEURONS], self._s[N_NEURONS:]
        self._pf = np.empty(N_NEURONS)
        self._mn = np.empty(N_NEURONS)
        self._mn_F, self._mn_E = self._mn[0::2], self._mn[1::2]
        self._diff = np.empty(N_JOINTS)
        self._command = np.empty(N_JOINTS)
        self._centre = self._stance.copy()  # stance + flexion_sign * ankle offset
        self._cached_dt: Optional[float] = None
        self._sway_dir = sway_current_direction()
        self.reset()

    @staticmethod
    def _pf_weights(c: CPGConfig) -> tuple:
        """alpha-scaled RG->PF weights on V and on q (per neuron), see CPGConfig.pf_source."""
        w = np.repeat(np.asarray(c.rg_to_pf, float), 2) * c.pf_alpha
        phi = np.repeat([pf_mix_angle(src) for src in c.pf_source], 2)
        q_scale = c.q_to_pf_scale / math.sqrt(max(c.sigma_s, 0.25))
        w_V, w_q = w * np.cos(phi), w * np.sin(phi) * q_scale
        w_V[np.abs(w_V) < 1e-15] = 0.0  # cos(pi/2) is not exactly 0
        return w_V, w_q

    # ----------------------------------------------------------------------------------- state
    @property
    def V(self) -> np.ndarray:
        """Membrane potentials of the 24 RG neurons (view; neuron 2 j + c, c = F, E)."""
        return self._z[:N_NEURONS]

    @property
    def q(self) -> np.ndarray:
        """Slow currents of the 24 RG neurons (view)."""
        return self._z[N_NEURONS : 2 * N_NEURONS]

    def reset(self, V0=None, q0=None) -> None:
        """Restart from `default_initial_state()` or from the given RG state (24,) each."""
        V, q = default_initial_state()
        self._z[:N_NEURONS] = self._state_vector("V0", V if V0 is None else V0)
        self._z[N_NEURONS : 2 * N_NEURONS] = self._state_vector("q0", q if q0 is None else q0)
        self.time = 0.0
        self._ankle_integral = 0.0
        self._set_ankle_offset(0.0)
        self._sensory.reset()
        self._sway_y = 0.0
        self._rest_sensory()
        self._update_outputs()

    def state_dict(self) -> dict:
        """Everything that evolves in time, as plain JSON-able values (for `load_state_dict`)."""
        return {
            "V": self.V.tolist(),
            "q": self.q.tolist(),
            "time": float(self.time),
            "ankle_integral": float(self._ankle_integral),
            "ankle_offset": float(self._ankle_offset),
            "knee_latch": [bool(v) for v in self._sensory.knee_latch],
            "sway_y": float(self._sway_y),
        }

    def load_state_dict(self, state: dict) -> None:
        """Continue from `state_dict()` of a network (possibly one with another config)."""
        missing = {"V", "q", "time", "ankle_integral", "ankle_offset", "knee_latch"} - set(state)
        if missing:
            raise ValueError(f"state lacks {sorted(missing)}")
        latch = list(state["knee_latch"])
        if len(latch) != 2:
            raise ValueError(f"knee_latch must have 2 values (left, right), got {latch!r}")
        numbers = {k: float(state[k]) for k in ("time", "ankle_integral", "ankle_offset")}
        if not all(math.isfinite(v) for v in numbers.values()):
            raise ValueError(f"time, ankle_integral, ankle_offset must be finite, got {numbers}")
        self.reset(V0=state["V"], q0=state["q"])
        self.time = numbers["time"]
        self._ankle_integral = numbers["ankle_integral"]
        self._set_ankle_offset(numbers["ankle_offset"])
        self._sensory.knee_latch = [bool(v) for v in latch]
        self._sway_y = float(state.get("sway_y", 0.0))  # optional: states saved before it existed
        if not math.isfinite(self._sway_y):
            raise ValueError(f"sway_y must be finite, got {state['sway_y']!r}")
        self._update_outputs()

    @staticmethod
    def _state_vector(name: str, value) -> np.ndarray:
        arr = np.array(value, dtype=float).reshape(-1)
        if arr.shape != (N_NEURONS,) or not np.all(np.isfinite(arr)):
            raise ValueError(
                f"{name} must be {N_NEURONS} finite values (2 per joint, F then E), got {value!r}"
            )
        return arr

    @property
    def activity(self) -> np.ndarray:
        """Last joint activities (12,): MN gain * (MN_F - MN_E), body-frame signs (cpg.config)."""
        return self._gain * self._diff

    @property
    def ankle_integral(self) -> float:
        """The integral of the torso pitch error held by the ankles' PI controller (rad s)."""
        return float(self._ankle_integral)

    @property
    def ankle_offset(self) -> float:
        """Current inertial adjustment of the ankles' centre of oscillation (rad, dorsiflexion)."""
        return self._ankle_offset

    def outputs(self) -> dict:
        """Copies of the layer outputs: V, q, PF, MN (24,), activity, command (12,) and the
        sensory neurons (cpg.sensory order: FF, FB, FL, FR, FS x 12, ES x 12; 0 = not measured)."""
        return {
            "V": self.V.copy(),
            "q": self.q.copy(),
            "PF": self._pf.copy(),
            "sensory": self._sensory.activity.copy(),
            "knee_latch": list(self._sensory.knee_latch),
            "MN": self._mn.copy(),
            "activity": self.activity,
            "command": self._command.copy(),
        }

    # ------------------------------------------------------------------------------------ step
    def step(self, dt: float, sensors: Sensors = NO_FEEDBACK) -> np.ndarray:
        """Advance the network by dt seconds and return the joint targets (12,) in rad."""
        if self._cached_dt is None or dt != self._cached_dt:  # the first step checks dt too
            self._prepare_dt(dt)
        self._k_active = self._k_const
        if self.config.sway_entrainment_gain != 0.0 and self._sway_y != 0.0:
            self._k_active = (
                self._k_const + (self.config.sway_entrainment_gain * self._sway_y) * self._k_sway
            )
        for _ in range(self._n_sub):
            self._rg_substep()
        self.time += dt
        self._sensory_inputs(sensors, dt)
        self._update_outputs()
        return self._command.copy()

    def _prepare_dt(self, dt: float) -> None:
        checks.positive("dt", dt, 0.1)
        self._n_sub = n_substeps(dt, self.config.max_substep)
        self._K, self._k_const = self._substep_operator(dt / self._n_sub)
        self._k_sway = self._current_operator(dt / self._n_sub) @ self._sway_dir
        self._cached_dt = dt

    def _substep_operator(self, h: float) -> tuple:
        """The substep of cpg.rg.rg_step written as one affine map of z = [V, q, tanh(kV), tanh V].

        V+ = dm V - gm q + gm A_f tanh(k V) + gm W tanh(V) + gm i_inj          eq. (7)
        q+ = ds q + (1 - ds) sigma_s (V+ - E_s)                                eq. (8)
        """
        c, n = self.config, N_NEURONS
        dm, ds = math.exp(-h / c.tau_m), math.exp(-h / c.tau_s)
        gm, gs = 1.0 - dm, (1.0 - ds) * c.sigma_s
        eye = np.eye(n)
        rows_V = np.hstack([dm * eye, -gm * eye, gm * c.A_f * eye, gm * self._W])
        rows_q = gs * rows_V
        rows_q[:, n : 2 * n] += ds * eye
        K = np.vstack([rows_V, rows_q])
        const = np.concatenate([np.full(n, gm * c.i_inj), np.full(n, gs * (gm * c.i_inj - c.E_s))])
        return K, const

    def _current_operator(self, h: float) -> np.ndarray:
        """(48, 24): how a per-neuron injected current enters one substep of eqs. (7)-(8)."""
        c = self.config
        gm = 1.0 - math.exp(-h / c.tau_m)
        gs = (1.0 - math.exp(-h / c.tau_s)) * c.sigma_s
        eye = np.eye(N_NEURONS)
        return np.vstack([gm * eye, gs * gm * eye])

    def _rg_substep(self) -> None:
        np.multiply(self._z_V, self._nonlin_scale, out=self._z_nonlin_rows)
        np.tanh(self._z_nonlin, out=self._z_nonlin)  # fast current's N-shape; bounded outputs
        np.dot(self._K, self._z, out=self._next)
        np.add(self._next, self._k_active, out=self._z_state)

    def _update_outputs(self) -> None:
        tmp = self._tmp
        np.multiply(self._pf_w, self._z_state_rows, out=self._pf_terms)
        np.add(self._pf_terms_V, self._pf_terms_q, out=tmp)
        tmp += self._s_pf  # already alpha (sensory - theta)
        expit(tmp, out=self._pf)  # PF layer, report §2.1.2
        np.multiply(self._pf, self._mn_alpha, out=tmp)
        tmp += self._s_mn  # already alpha (sensory - theta)
        expit(tmp, out=self._mn)  # MN layer, report §2.1.3
        np.subtract(self._mn_F, self._mn_E, out=self._diff)
        np.multiply(self._out_scale, self._diff, out=self._command)
        self._command += self._centre

    def _set_ankle_offset(self, offset: float) -> None:
        self._ankle_offset = offset
        for j in self._ankle_idx:
            self._centre[j] = self._stance[j] + self._sign[j] * offset

    # ------------------------------------------------------------------------- sensory neurons
    def _sensory_inputs(self, s: Sensors, dt: float) -> None:
        """Sensory drive of the PF/MN layers (cpg.sensory) and the ankles' centre adjustment."""
        self._ankle_centre(s.torso_pitch, dt)
        self._sway_y = sway_offset(self.config, s)
        if self._sensory.uses(s.com_x, s.com_y, s.joint_angles):
            self._sensory.compute(s.com_x, s.com_y, s.joint_angles, self._s)
            self._had_feedback = True
        elif self._had_feedback:  # feedback just stopped: back to the resting drive
            self._rest_sensory()

    def _rest_sensory(self) -> None:
        self._s_pf[:] = self._sensory.pf_rest
        self._s_mn[:] = self._sensory.mn_rest
        self._sensory.activity[:] = 0.0
        self._had_feedback = False

    def _ankle_centre(self, torso_pitch: Optional[float], dt: float) -> None:
        """Shift the ankles' centre of oscillation to hold the torso pitch (paper §V-VI)."""
        c = self.config
        if c.ankle_pitch_kp == 0.0 and c.ankle_pitch_ki == 0.0:
            return
        error = 0.0 if torso_pitch is None else torso_pitch - c.target_torso_pitch
        if c.ankle_pitch_ki > 0.0:
            limit = c.ankle_offset_max / c.ankle_pitch_ki  # anti-windup
            self._ankle_integral = min(limit, max(-limit, self._ankle_integral + error * dt))
        u = c.ankle_pitch_kp * error + c.ankle_pitch_ki * self._ankle_integral
        self._set_ankle_offset(-min(c.ankle_offset_max, max(-c.ankle_offset_max, u)))
