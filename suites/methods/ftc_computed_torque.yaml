# Computed torque (kp 100, kd 20) with the generalized-momentum bank: after an actuator
# isolation the loop subtracts the momentum f-hat from that joint's command
# (docs/fault-tolerance.md). Thresholds calibrated by the benchmark on the train split.
name: ftc_computed_torque
kind: controller
controller: {type: computed_torque, kp: 100.0, kd: 20.0}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
