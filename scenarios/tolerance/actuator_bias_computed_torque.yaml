# ch3_momentum_actuator_q3 under computed torque (issue 25's FTC figures): an abrupt
# additive actuator bias of 2.0 N*m on q3 at 3.0 s, 10 s run, reference 0.2 Hz.
# The momentum observer isolates "actuator q3" and the loop subtracts its f-hat from
# computed torque's command (docs/fault-tolerance.md); with `supervisor: {response: none}`
# the bias stays in. Look at: summary.json's metrics.actuator_bias_q3 (peak_deviation,
# recovery_time, rmse_after_recovery, control_effort_post_onset; docs/metrics.md),
# against the same seed with no response and fault-free (output.baseline).
name: actuator_bias_computed_torque
duration: 10.0
seed: 0
faults:
  - {id: actuator_bias_q3, target: actuator, joint: q3, type: bias, magnitude: 2.0, onset: 3.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.2}
fdi:
  observer: {type: momentum}
  # Thresholds from 20 fault-free seeded runs: anat-mj calibrate scenarios/tolerance/actuator_bias_computed_torque.yaml
  detector: {type: threshold, calibration: actuator_bias_computed_torque.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: computed_torque, kp: 100.0, kd: 20.0}
output: {rerun: false, baseline: true}
