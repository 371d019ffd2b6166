# CI sweep: 8 one-second runs of the sensor-bias example (STW-TOSM GOS with its
# calibrated thresholds): two joints x two bias sizes x two seeds. About 1 s of CPU
# per run; anat-mj sweep scenarios/sweeps/ci_small.yaml -j 2 takes a few seconds.
name: ci_small
base: ../examples/sensor_bias.yaml
set:
  duration: 1.0
  faults[0].onset: 0.5
  fdi.detector.startup: 0.2
  output.settling_time: 0.2
  output.rerun: false
grid:
  faults[0].joint: [q2, q3]
  faults[0].magnitude: [0.02, 0.1]
seeds: 2
