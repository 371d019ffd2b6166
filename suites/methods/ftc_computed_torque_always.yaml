# Computed torque (kp 100, kd 20) with the generalized-momentum f-hat (K = 10 /s)
# subtracted on every joint from t = 0 (compensation: always): the thesis-gain
# counterpart of ftc_dob_computed_torque, to set beside ftc_computed_torque (f-hat
# subtracted after an isolation).
name: ftc_computed_torque_always
kind: controller
controller: {type: computed_torque, kp: 100.0, kd: 20.0, compensation: always, fhat_source: momentum}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
