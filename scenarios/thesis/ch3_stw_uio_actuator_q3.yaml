# ch3_stw_uio: an abrupt additive actuator bias of 2.0 N*m on q3 at 3.0 s, 10 s run.
# super-twisting UIO (eqs. 3.54-3.62), DOS, fault residuals |dtau^_j| = |M(y) z_eq,j|; thesis table 3.2 (identity).
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Look at: the alarm.* columns after 3.0 s: the residuals that fire form row q3 of
# table 3.2 (anat-mj fdi-tables measures it); fhat.q3 against tau_act.q3 - tau_cmd.q3
# for an actuator fault.
name: ch3_stw_uio_actuator_q3
duration: 10.0
seed: 0
faults:
  - {id: actuator_bias_q3, target: actuator, joint: q3, type: bias, magnitude: 2.0, onset: 3.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: stw_uio, scheme: dos, residual: fault}
  detector: {type: threshold, calibration: ch3_stw_uio_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in chapter 3 (its PD, eq. 3.36, takes no f̂;
# accommodation is chapter 4's, §4.4): without this the loop would subtract f̂
# from the PD's command after the isolation (docs/fault-tolerance.md).
supervisor: {response: none}
output: {rerun: false}
