# The super-twisting unknown-input observer bank of chapter 3 (DOS scheme, actuator
# isolation, fault-estimate residuals), with the threshold detector of its thesis runs,
# calibrated by the benchmark on the suite's fault-free train seeds.
name: stw_uio
kind: detector
fdi:
  observer: {type: stw_uio, scheme: dos, residual: fault}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
