# ch3_hgo_pd: an abrupt additive sensor bias of 0.02 rad on q4 at 15.0 s, 40 s run.
# HGO + PD of thesis 3.1.4.1, DOS, output residuals, observer started off the plant; thesis table 3.1 (identity).
# Default encoder noise and model mismatch; the 3.1.4.1 initial conditions: plant q = (0.25+0.5 m, 0.75, 0.5, 1.25, 0.45), observer q^ = (1.25 m, 1.25, 0.25, 0.25, 0.75) (lift shifted into its range, see docs/thesis-notes.md).
# Look at: the alarm.* columns after 15.0 s: the residuals that fire form row q4 of
# table 3.1 (anat-mj fdi-tables measures it); fhat.q4 against tau_act.q4 - tau_cmd.q4
# for an actuator fault.
name: ch3_hgo_pd_sensor_q4
duration: 40.0
seed: 0
faults:
  - {id: sensor_bias_q4, target: sensor, joint: q4, type: bias, magnitude: 0.02, onset: 15.0}
robot: {model: anat5}
initial: {q: {q1: 0.75, q2: 0.75, q3: 0.5, q4: 1.25, q5: 0.45}}
reference: {type: hold}
fdi:
  observer: {type: hgo, scheme: dos, qhat0: [1.25, 1.25, 0.25, 0.25, 0.75]}
  detector: {type: threshold, calibration: ch3_hgo_pd_fault_free.calibration.json, persistence: 0.005, startup: 2.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as in chapter 3 (fault tolerance is chapter 4's):
# without this the supervisor corrects the identified bias after the isolation.
supervisor: {response: none}
output: {rerun: false}
