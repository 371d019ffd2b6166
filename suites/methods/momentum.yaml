# The generalized-momentum residual (De Luca & Mattone 2003; docs/observers.md) with
# the threshold detector, calibrated by the benchmark on the suite's fault-free train
# seeds. Isolates actuator faults (identity signature on tau_j).
name: momentum
kind: detector
fdi:
  observer: {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
