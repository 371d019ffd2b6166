# Chapter 3's PD + gravity (eq. 3.36) with the generalized-momentum bank: after an
# actuator isolation the loop subtracts the momentum f-hat (docs/fault-tolerance.md).
name: ftc_pd
kind: controller
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
