# The FTC benchmark suite on anat5, version 1 (docs/benchmark.md, suites/README.md).
# Every run: anat5 tracking chapter 4's 0.1 Hz sine (q1 0.05 m), the default encoder
# noise and model mismatch, one fault from the cases below. A method (a controller with
# its supervisor and FDI) adds its keys; each case also runs with response: none and
# fault-free on the same seed. `anat-mj bench ftc-anat5-v1 --method FILE`.
suite: ftc-anat5
version: 1
kind: ftc
description: >-
  Abrupt actuator faults (bias, loss of effectiveness, stuck, float) of 10 % and 20 %
  of each joint's force limit, sensor biases and a payload, on every joint of anat5,
  with onsets at 4 s or 6 s of 10 s runs.
base:
  robot: {model: anat5}
  duration: 10.0
  initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
  reference: {type: sine, amplitude: {q1: 0.05, q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
  output: {rerun: false}
joints: [q1, q2, q3, q4, q5]
onsets: [4.0, 6.0]
multipliers: [1, 2]
profiles:
  abrupt: {}
# Floors: 10 % of the force limit (500 N on the lift, 20 N*m on the rotary joints) for
# an actuator bias; a loss of 25 % of the torque; a sensor bias of 0.01 rad (1 mm on
# the lift), 100 sigma of the encoder noise; a 1 kg payload.
classes:
  actuator.bias: {floor: {q1: 50.0, q2: 2.0, q3: 2.0, q4: 2.0, q5: 2.0}}
  actuator.loss_of_effectiveness: {floor: 0.25}
  actuator.stuck: {}
  actuator.float: {}
  sensor.bias: {floor: {q1: 1.0e-3, q2: 0.01, q3: 0.01, q4: 0.01, q5: 0.01}}
  component.payload: {floor: 1.0}
fault_free: 0.5
splits: {train: 1, validation: 1, test: 2}
calibration_runs: 20
content_hash: 9c458bd243e42baf24048ff0fcdfcf97947d92a450223f12dcbb25c82265248e
