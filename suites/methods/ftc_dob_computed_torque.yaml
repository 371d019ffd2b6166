# The fastest recovery from abrupt actuator faults found on this plant (beyond the
# thesis; docs/benchmark.md "The fastest configuration"): a disturbance-observer-based
# computed torque. The generalized-momentum observer at K = 60 /s estimates the joint
# forces the nominal model misses, and the controller subtracts that estimate on every
# joint from t = 0 (compensation: always), so a fault is cancelled within ~1/K without
# waiting for an isolation; stiff gains (kp 1600, kd 80: wn 40 rad/s, zeta 1) keep the
# estimate's ripple small in the error. Chosen on the validation split of the abrupt
# actuator biases (benchmarks/ftc_gain_study.py); never tuned on the test split.
name: ftc_dob_computed_torque
kind: controller
controller: {type: computed_torque, kp: 1600.0, kd: 80.0, compensation: always, fhat_source: momentum}
fdi:
  observer: {type: momentum, gain: 60.0}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
supervisor: {response: auto}
