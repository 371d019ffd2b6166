# The FDI benchmark suite on anat5, version 1 (docs/benchmark.md, suites/README.md).
# Every run: anat5 under PD + gravity tracking a 0.1 Hz sine on all five joints, the
# default encoder noise and model mismatch, one fault (or none) from the cases below.
# A method (a detector) adds its fdi block; `anat-mj bench fdi-anat5-v1 --method FILE`.
suite: fdi-anat5
version: 1
kind: fdi
description: >-
  Sensor (bias, scale, drift, stuck, noise), actuator (bias, loss of effectiveness,
  stuck, float) and component (payload, friction) faults on every joint of anat5, at
  1, 2, 5 and 10 times each type's detectability floor, abrupt, incipient and
  intermittent, with onsets at 4 s or 6 s of 10 s runs, and fault-free runs.
base:
  robot: {model: anat5}
  duration: 10.0
  initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
  reference: {type: sine, amplitude: {q1: 0.02, q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
  controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
  supervisor: {response: none}
  output: {rerun: false}
joints: [q1, q2, q3, q4, q5]
onsets: [4.0, 6.0]
multipliers: [1, 2, 5, 10]
profiles:
  abrupt: {}
  incipient: {rate: 2.0}
  intermittent: {period: 1.0, duty: 0.5}
# Floors (suites/README.md gives each derivation): sensor faults from the encoder
# noise sigma (1e-5 m on q1, 1e-4 rad elsewhere) and the reference's amplitude;
# actuator and component faults from the generalized-momentum residual's calibrated
# threshold on each joint (5.0 N, 0.1, 0.075, 0.05, 0.035 N*m) over the fault-free
# RMS torque or velocity of that joint.
classes:
  sensor.bias: {floor: {q1: 1.0e-4, q2: 1.0e-3, q3: 1.0e-3, q4: 1.0e-3, q5: 1.0e-3}}
  sensor.scale: {floor: {q1: 1.0e-4, q2: 3.0e-3, q3: 5.0e-3, q4: 5.0e-3, q5: 5.0e-3}}
  sensor.drift: {type: bias, profile: ramp, ramp_time: 2.0, floor: {q1: 1.0e-4, q2: 1.0e-3, q3: 1.0e-3, q4: 1.0e-3, q5: 1.0e-3}}
  sensor.stuck: {}
  sensor.noise: {floor: {q1: 1.0e-5, q2: 1.0e-4, q3: 1.0e-4, q4: 1.0e-4, q5: 1.0e-4}}
  actuator.bias: {floor: {q1: 5.0, q2: 0.1, q3: 0.075, q4: 0.05, q5: 0.035}}
  actuator.loss_of_effectiveness: {floor: {q1: 0.035, q2: 0.37, q3: 0.41, q4: 0.5, q5: 0.63}}
  actuator.stuck: {}
  actuator.float: {}
  component.payload: {floor: 0.5}
  component.friction: {floor: {q1: 560.0, q2: 0.67, q3: 0.75, q4: 0.54, q5: 0.4}}
fault_free: 0.6
splits: {train: 1, validation: 1, test: 1}
calibration_runs: 20
content_hash: 09add783d3435319fe45e3e2952f19b2ab2295ea3a4bbc7f6cf020de79062f94
