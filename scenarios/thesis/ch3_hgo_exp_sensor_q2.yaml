# ch3_hgo_exp: an abrupt additive sensor bias of 0.02 rad on q2 at 15.0 s, 40 s run.
# exponential HGO (S_theta, eqs. 3.32-3.35, theta = 40 /s), DOS, output residuals |y_j - q^_j|; thesis table 3.1 (identity).
# Default encoder noise and model mismatch; zero initial conditions (q1 at its 0.9 m home: 0 m is outside the lift's range).
# Look at: the alarm.* columns after 15.0 s: the residuals that fire form row q2 of
# table 3.1 (anat-mj fdi-tables measures it); fhat.q2 against tau_act.q2 - tau_cmd.q2
# for an actuator fault.
name: ch3_hgo_exp_sensor_q2
duration: 40.0
seed: 0
faults:
  - {id: sensor_bias_q2, target: sensor, joint: q2, type: bias, magnitude: 0.02, onset: 15.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: hgo_exp, scheme: dos, theta: 40.0}
  detector: {type: threshold, calibration: ch3_hgo_exp_fault_free.calibration.json, persistence: 0.005, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in chapter 3 (fault tolerance is chapter 4's):
# without this the supervisor corrects the identified bias after the isolation.
supervisor: {response: none}
output: {rerun: false}
