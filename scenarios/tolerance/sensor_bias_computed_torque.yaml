# An abrupt additive bias of 0.05 rad on the q3 encoder at t = 5 s.
# Look at: y.q3 jumping away from the true q.q3 at 5 s; the GOS residuals of every
# observer that reads sensor q3 crossing their calibrated thresholds (table 4.1's
# signature), the isolation "sensor q3", and the supervisor's response: it identifies
# the bias from the reading's jump and corrects the reading (qhat.q3, the feedback the
# PD uses, is back on q.q3 19 ms after the onset). The run prints q3's post-fault
# tracking beside the same seed with `supervisor: {response: none}` and fault-free.
name: sensor_bias_computed_torque
robot: {model: anat5}
duration: 10.0
seed: 2
reference:
  type: sine
  amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}
  frequency: 0.2
faults:
  - id: bias_q3
    target: sensor
    joint: q3
    type: bias
    magnitude: 0.05
    onset: 5.0
fdi:
  observer: {type: stw_tosmo, scheme: gos}
  # Thresholds from 20 fault-free seeded runs: anat-mj calibrate scenarios/tolerance/sensor_bias_computed_torque.yaml
  detector: {type: threshold, calibration: sensor_bias_computed_torque.calibration.json, startup: 1.0}
controller: {type: computed_torque, kp: 100.0, kd: 20.0}
# The first command of the README: also run `supervisor: {response: none}` and the
# fault-free run on the same seed, and print q3's post-fault tracking in all three.
output: {baseline: true}
