# Two faults in one run, two FDI banks: a 0.03 rad bias on the q3 encoder at 3 s and
# an additive 2 N·m actuator bias on q4 at 6 s. The GOS STW-TOSM bank isolates sensor
# faults, the generalized-momentum bank actuator faults (docs/fault-tolerance.md).
# Look at: the sensor isolation and the reading's correction at 3 s (the momentum
# residuals kicked by the reading's jump are explained by it: no actuator response);
# then momentum.tau4 rising at 6 s, isolated as actuator q4, and f̂ subtracted from
# q4's command. Each fault is credited only to the alarms of its own signature row.
name: mixed_faults
robot: {model: anat5}
duration: 10.0
seed: 4
reference:
  type: sine
  amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}
  frequency: 0.2
faults:
  - {id: sensor_q3, target: sensor, joint: q3, type: bias, magnitude: 0.03, onset: 3.0}
  - {id: actuator_q4, target: actuator, joint: q4, type: bias, magnitude: 2.0, onset: 6.0}
fdi:
  observer:
    - {type: stw_tosmo, scheme: gos}
    - {type: momentum}
  # Thresholds of both banks from 20 fault-free seeded runs: anat-mj calibrate scenarios/examples/mixed_faults.yaml
  detector: {type: threshold, calibration: mixed_faults.calibration.json, startup: 1.0}
controller:
  type: pd
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
output: {baseline: true}
