# An EKF on the nominal model with a windowed normalised-innovation test in joint-force
# coordinates (docs/observers.md, "kalman"; actuator isolation), with the threshold
# detector, calibrated by the benchmark on the suite's fault-free train seeds.
name: kalman
kind: detector
fdi:
  observer: {type: kalman}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
