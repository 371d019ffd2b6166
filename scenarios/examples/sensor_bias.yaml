# An abrupt additive bias of 0.05 rad on the q3 encoder at t = 5 s.
# Look at: y.q3 jumping away from the true q.q3 at 5 s while q3 itself moves the
# other way: the PD tracks the corrupted reading, so the true joint drifts by the bias.
name: sensor_bias
robot: {model: anat5}
duration: 10.0
seed: 2
reference: {type: hold}
faults:
  - id: bias_q3
    target: sensor
    joint: q3
    type: bias
    magnitude: 0.05
    onset: 5.0
controller:
  type: pd
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]   # q1 carries the arm's weight: see docs/scenarios.md
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
