# Two banks at once: the momentum residual (actuator isolation) and the STW-TOSM GOS
# bank (sensor isolation), each with its threshold detector, calibrated by the
# benchmark on the suite's fault-free train seeds (one file holds both banks').
name: momentum_gos
kind: detector
fdi:
  observer: [{type: momentum}, {type: stw_tosmo, scheme: gos, residual: output}]
  detector:
    - {type: threshold, persistence: 0.02, startup: 1.0}
    - {type: threshold, persistence: 0.005, startup: 1.0}
