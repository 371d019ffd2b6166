# A 2 kg payload picked up at the tool at t = 3 s, growing in over 0.5 s (ramp).
# Look at: the lift q1 sagging when the payload arrives (its gravity load rises by
# 2 kg x 9.81 m/s^2 while the nominal gravity compensation does not know), then the
# PD settling at a new, lower height.
name: payload
robot: {model: anat5}
duration: 8.0
seed: 4
reference: {type: hold}
faults:
  - id: payload
    target: component
    joint: q5
    type: payload
    magnitude: 2.0
    onset: 3.0
    profile: ramp
    ramp_time: 0.5
controller:
  type: pd
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]   # q1 carries the arm's weight: see docs/scenarios.md
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
