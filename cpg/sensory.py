"""Sensory neurons (report §2.1.4) and their projections onto the PF and MN layers.

Sensory neurons are sigmoid units, s = sigmoid(slope (x - threshold)):
  FF, FB  fall forward / back: x = +com_x / -com_x            -> PF of the ankles (and hips)
  FL, FR  fall left / right:   x = +com_y / -com_y            -> PF of hip and ankle rolls
  FS_j    flexor sensor:       x = +flexion_j (rad from stance) -> MN E of joint j
  ES_j    extensor sensor:     x = -flexion_j                  -> MN F of joint j
  AS      anterior extreme: hip flexion >= as_threshold latches knee extension (MN E up, F down)
          until the hip flexion falls to as_release (a stateful reflex, kept outside the matrices).
The projections are weight matrices G_PF, G_MN (gains of CPGConfig); a zero gain removes the
feedback. The layer returns the sigmoid arguments' sensory part, alpha (G s - theta), so that
PF = sigmoid(alpha w V + [alpha (G_PF s - theta)]) as in report §2.1.2-2.1.3.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
from scipy.special import expit

from cpg.config import JOINTS, N_JOINTS, N_NEURONS, CPGConfig, neuron_index

FF, FB, FL, FR = 0, 1, 2, 3
_FS0 = 4
_ES0 = _FS0 + N_JOINTS
N_SENSORY = _ES0 + N_JOINTS

_TO_RIGHT = (("r_hip_roll", "F"), ("r_ankle_roll", "F"), ("l_hip_roll", "E"), ("l_ankle_roll", "E"))
_TO_LEFT = (("l_hip_roll", "F"), ("l_ankle_roll", "F"), ("r_hip_roll", "E"), ("r_ankle_roll", "E"))


def projection_matrices(c: CPGConfig) -> tuple:
    """G_PF, G_MN (24, N_SENSORY): sensory neuron -> PF / MN neuron weights."""
    g_pf = np.zeros((N_NEURONS, N_SENSORY))
    g_mn = np.zeros((N_NEURONS, N_SENSORY))
    for side in ("l", "r"):
        ankle, hip = f"{side}_ankle_pitch", f"{side}_hip_pitch"
        # falling forward -> plantarflex (E); falling back -> dorsiflex (F)
        g_pf[neuron_index(ankle, "E"), FF] += c.fall_ankle_gain
        g_pf[neuron_index(ankle, "F"), FB] += c.fall_ankle_gain
        # optional: falling forward -> hip flexion (F); back -> extension (E)
        g_pf[neuron_index(hip, "F"), FF] += c.fall_hip_gain
        g_pf[neuron_index(hip, "E"), FB] += c.fall_hip_gain
    for target in _TO_RIGHT:  # CoM too far left -> move the pelvis towards the right leg
        g_pf[neuron_index(*target), FL] += c.lateral_fall_gain
    for target in _TO_LEFT:
        g_pf[neuron_index(*target), FR] += c.lateral_fall_gain
    for j, joint in enumerate(JOINTS):  # joint-range reflexes
        g_mn[neuron_index(joint, "E"), _FS0 + j] += c.es_gain
        g_mn[neuron_index(joint, "F"), _ES0 + j] += c.es_gain
    return g_pf, g_mn


class SensoryLayer:
    """Computes alpha (sensory - theta) for the PF and MN layers from one Sensors reading."""

    def __init__(self, c: CPGConfig) -> None:
        self.config = c
        g_pf, g_mn = projection_matrices(c)
        self._g = np.vstack([c.pf_alpha * g_pf, c.mn_alpha * g_mn])  # PF rows, then MN rows
        self.pf_rest = np.full(N_NEURONS, -c.pf_alpha * c.pf_theta)  # no feedback at all
        self.mn_rest = np.full(N_NEURONS, -c.mn_alpha * c.mn_theta)
        self._rest = np.concatenate([self.pf_rest, self.mn_rest])
        slope = np.empty(N_SENSORY)
        slope[[FF, FL]], slope[[FB, FR]] = c.fall_alpha, -c.fall_alpha
        slope[_FS0:_ES0], slope[_ES0:] = c.es_alpha, -c.es_alpha
        offset = np.empty(N_SENSORY)
        offset[:_FS0] = -c.fall_alpha * c.fall_threshold
        offset[_FS0:] = -c.es_alpha * c.es_threshold
        self._slope, self._offset = slope, offset
        self._stance = np.asarray(c.stance, float)
        self._sign = np.asarray(c.flexion_sign, float)
        self._x = np.zeros(N_SENSORY)
        self._fs, self._es = self._x[_FS0:_ES0], self._x[_ES0:]
        self._flexions = self._x[_FS0:].reshape(2, N_JOINTS)  # rows: FS and ES inputs, the same
        self.activity = np.zeros(N_SENSORY)  # last sensory-neuron outputs (0 = not measured)
        self._hips = [JOINTS.index("l_hip_pitch"), JOINTS.index("r_hip_pitch")]
        self._knees_F = [neuron_index("l_knee", "F"), neuron_index("r_knee", "F")]
        self._knees_E = [neuron_index("l_knee", "E"), neuron_index("r_knee", "E")]
        self.reset()

    def reset(self) -> None:
        self.knee_latch = [False, False]
        self.activity[:] = 0.0

    def uses(self, com_x: Optional[float], com_y: Optional[float], angles) -> bool:
        c = self.config
        return (
            (com_x is not None and (c.fall_ankle_gain > 0 or c.fall_hip_gain > 0))
            or (com_y is not None and c.lateral_fall_gain > 0)
            or (angles is not None and (c.es_gain > 0 or c.as_gain > 0))
        )

    def compute(self, com_x, com_y, angles, out: np.ndarray) -> None:
        """Write alpha (G s - theta) into out (48,): the PF layer's 24, then the MN layer's."""
        x, s = self._x, self.activity
        x[FF] = x[FB] = 0.0 if com_x is None else com_x
        x[FL] = x[FR] = 0.0 if com_y is None else com_y
        if angles is not None:  # the flexion in the body frame, into both rows
            np.subtract(angles, self._stance, out=self._flexions)
            self._flexions *= self._sign
        np.multiply(x, self._slope, out=s)
        s += self._offset
        expit(s, out=s)
        if com_x is None:
            s[FF] = s[FB] = 0.0
        if com_y is None:
            s[FL] = s[FR] = 0.0
        if angles is None:
            s[_FS0:] = 0.0
        np.dot(self._g, s, out=out)  # one weight per row at most: bit for bit the two dots
        out += self._rest
        if angles is not None and self.config.as_gain > 0:
            self._knee_extension_reflex(out[N_NEURONS:])

    def _knee_extension_reflex(self, out_mn: np.ndarray) -> None:
        """AS: hip flexion at its anterior extreme straightens the knee until the hip returns."""
        c = self.config
        drive = c.mn_alpha * c.as_gain
        for side, hip in enumerate(self._hips):
            hip_flexion = self._fs.item(hip)
            if hip_flexion >= c.as_threshold:
                self.knee_latch[side] = True
            elif hip_flexion <= c.as_release:
                self.knee_latch[side] = False
            if self.knee_latch[side]:
                out_mn[self._knees_E[side]] += drive
                out_mn[self._knees_F[side]] -= drive
