# Momentum-f̂ variant of ch4_ftc_smc_ftc_q1.yaml (issue 12): the same run, gains unchanged, with a
# generalized-momentum bank added (docs/observers.md) and the controller's f̂ taken
# from it (fhat_source: momentum), u_c = -f̂ on every joint from t = 0 (compensation:
# always). The first bank (stw_tosmo) still
# gives the controller its velocity x̂2 (§4.6); both banks share the ch4 detector.
# Chapter 4 FTC run: abrupt additive actuator fault of 50 N on q1
# (10 % of its torque limit) at 15 s, under smc_ftc (docs/control.md).
# Noise and model mismatch are the defaults (on). Compare: anat-mj compare scenarios/thesis/ch4_ftc_*.yaml
name: ch4_ftc_smc_ftc_momentum_q1
robot: {model: anat5}
duration: 40.0
timestep: 0.001
seed: 7
reference:
  type: sine
  amplitude: {q1: 0.05, q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}
  frequency: 0.1
faults:
  - id: act_q1
    target: actuator
    joint: q1
    type: bias
    magnitude: 50.0
    onset: 15.0
    profile: abrupt
fdi:
  observer:
    - {type: stw_tosmo, scheme: dos, residual: fault}   # eq. 4.18: x2hat for the controller
    - {type: momentum}                                  # r = K(p - ...) -> dtau: the controller's f̂
  detector: {type: threshold, threshold: [30.0, 1.5, 1.5, 1.5, 1.5], persistence: 0.02, startup: 1.0}
controller:
  type: smc_ftc                  # eqs. 4.24-4.27, defaults of docs/control.md
  fhat_source: momentum
output: {rerun: false}
