# ch3_stw_uio_p05: an abrupt additive actuator bias of 50.0 N on q1 at 3.0 s, 10 s run.
# super-twisting UIO (eqs. 3.54-3.62) with the filter p = 0.5 s (eq. 3.61; default 0.2 s), DOS, fault residuals |dtau^_j| = |M(y) z_eq,j|; thesis table 3.2 (identity).
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Look at: the alarm.* columns after 3.0 s: the residuals that fire form row q1 of
# table 3.2 (anat-mj fdi-tables measures it); fhat.q1 against tau_act.q1 - tau_cmd.q1
# for an actuator fault.
name: ch3_stw_uio_p05_actuator_q1
duration: 10.0
seed: 0
faults:
  - {id: actuator_bias_q1, target: actuator, joint: q1, type: bias, magnitude: 50.0, onset: 3.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: stw_uio, scheme: dos, residual: fault, filter_tau: 0.5}
  detector: {type: threshold, calibration: ch3_stw_uio_p05_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in chapter 3 (its PD, eq. 3.36, takes no f̂;
# accommodation is chapter 4's, §4.4): without this the loop would subtract f̂
# from the PD's command after the isolation (docs/fault-tolerance.md).
supervisor: {response: none}
output: {rerun: false}
