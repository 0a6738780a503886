"""Rowat-Selverston central pattern generator for humanoid walking (pure numpy/scipy).

How a robot uses it::

    from cpg import CPGConfig, CPGNetwork, Sensors, JOINTS, PAPER_SPACE

    base = CPGConfig(stance=my_stance, flexion_sign=my_signs, amplitude=my_amplitudes)
    config = PAPER_SPACE.to_config(u, base)      # u in [0, 1]^3 from the learner
    net = CPGNetwork(config)
    for each control step (dt = 1/240 ... 1/1000 s):
        q_cmd = net.step(dt, Sensors(joint_angles=q_measured, com_x=..., com_y=...,
                                     torso_pitch=...))
        send q_cmd[i] as the position target of joint JOINTS[i]

What the robot side supplies:

- `CPGConfig.stance` (rad, JOINTS order): the posture the rhythm oscillates around;
  `flexion_sign` (+1/-1 per joint): maps the network's body-frame activities (hip/knee/shoulder
  + = flexion, ankle pitch + = dorsiflexion, hip/ankle roll + = towards that leg's side; see
  `cpg.config`) onto the robot's joint axes; `amplitude` (rad per unit activity) scales the
  swing to the robot's size. Everything else has working defaults.
- `Sensors` fields, all optional (None = not measured; `Sensors()` = open loop):
  `joint_angles` (12,) rad in the commands' convention -> ES/FS joint-range reflexes (`es_gain`,
  on by default) and the AS knee-extension reflex (`as_gain`, off by default); `com_x`, `com_y`
  (m) = ground projection of the CoM minus the support-polygon centre (+x forward, +y left) ->
  fall-forward/back neurons on the ankles (`fall_ankle_gain`, on; `fall_hip_gain`, off) and
  fall-left/right on the rolls (`lateral_fall_gain`, off); `torso_pitch` (rad, + forward) ->
  inertial adjustment of the ankles' centre of oscillation towards `target_torso_pitch`
  (`ankle_pitch_kp`, `ankle_pitch_ki`, off by default); `com_y` also entrains the hip-roll
  rhythm to the lateral sway (`sway_entrainment_gain`, a current into the hip-roll RG neurons,
  off by default; with `sway_half_spacing_m` > 0 the foot contacts refer com_y to the feet's
  midpoint in single support). `torso_roll` is accepted but not read by the current network.
  A zero gain switches a feedback off.

`step(dt, sensors)` returns a new ndarray (12,) of joint position targets in rad, JOINTS order:
stance + flexion_sign * (amplitude * MN gain * (MN_F - MN_E) [+ ankle offset on ankle pitch]).
Internally dt is split into substeps of at most `max_substep`; the same config and the same
sensor sequence always give the same commands. `net.reset()` restarts the rhythm;
`net.load_state_dict(old.state_dict())` continues it in another network (e.g. after a parameter switch);
`net.outputs()` exposes every layer for plots and debugging.

Learners: `PAPER_SPACE` (MN gain pitch, MN gain roll, sigma_s) and `REPORT_SPACE` (RG->PF weights
of hip roll, hip pitch, knee, ankle pitch) map u in [0, 1]^d to a CPGConfig via
`to_config(u, base)`; `classify_behaviour(sigma_s, sigma_f)` gives a neuron's intrinsic behaviour.
"""

from cpg.behaviour import BEHAVIOURS, behaviour_map, classify_behaviour
from cpg.config import CELLS, JOINTS, CPGConfig, Synapse, default_wiring, neuron_index
from cpg.network import CPGNetwork, coupling_matrix
from cpg.sensors import NO_FEEDBACK, Sensors
from cpg.spaces import PAPER_SPACE, REPORT_SPACE, Dimension, ParameterSpace, get_space

__all__ = [
    "BEHAVIOURS",
    "behaviour_map",
    "CELLS",
    "JOINTS",
    "NO_FEEDBACK",
    "PAPER_SPACE",
    "REPORT_SPACE",
    "CPGConfig",
    "CPGNetwork",
    "Dimension",
    "ParameterSpace",
    "Sensors",
    "Synapse",
    "classify_behaviour",
    "coupling_matrix",
    "default_wiring",
    "get_space",
    "neuron_index",
]
