# The high-gain observer bank of chapter 3 (eq. 3.3; DOS scheme, sensor isolation),
# with the threshold detector of its thesis runs, calibrated by the benchmark on the
# suite's fault-free train seeds.
name: hgo
kind: detector
fdi:
  observer: {type: hgo, scheme: dos}
  detector: {type: threshold, persistence: 0.005, startup: 1.0}
