# ch3_hgo: an abrupt additive sensor bias of 0.02 rad on q3 at 15.0 s, 40 s run.
# HGO (eigenvalue assignment, eqs. 3.13-3.27), DOS, output residuals |y_j - q^_j|; thesis table 3.1 (identity).
# Default encoder noise and model mismatch; zero initial conditions (q1 at its 0.9 m home: 0 m is outside the lift's range).
# Look at: the alarm.* columns after 15.0 s: the residuals that fire form row q3 of
# table 3.1 (anat-mj fdi-tables measures it); fhat.q3 against tau_act.q3 - tau_cmd.q3
# for an actuator fault.
name: ch3_hgo_sensor_q3
duration: 40.0
seed: 0
faults:
  - {id: sensor_bias_q3, target: sensor, joint: q3, type: bias, magnitude: 0.02, onset: 15.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: hgo, scheme: dos}
  detector: {type: threshold, calibration: ch3_hgo_fault_free.calibration.json, persistence: 0.005, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in chapter 3 (fault tolerance is chapter 4's):
# without this the supervisor corrects the identified bias after the isolation.
supervisor: {response: none}
output: {rerun: false}
