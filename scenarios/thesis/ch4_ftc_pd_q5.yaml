# Chapter 4 FTC run: abrupt additive actuator fault of 2 N·m on q5
# (10 % of its torque limit) at 15 s, under pd (docs/control.md).
# Noise and model mismatch are the defaults (on). Compare: anat-mj compare scenarios/thesis/ch4_ftc_*.yaml
name: ch4_ftc_pd_q5
robot: {model: anat5}
duration: 40.0
timestep: 0.001
seed: 7
reference:
  type: sine
  amplitude: {q1: 0.05, q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}
  frequency: 0.1
faults:
  - id: act_q5
    target: actuator
    joint: q5
    type: bias
    magnitude: 2.0
    onset: 15.0
    profile: abrupt
fdi:
  observer: {type: stw_tosmo, scheme: dos, residual: fault}   # eq. 4.18, x2hat and z_eq per joint
  detector: {type: threshold, threshold: [30.0, 1.5, 1.5, 1.5, 1.5], persistence: 0.02, startup: 1.0}
controller:
  type: pd                       # eq. 3.36, no FTC; q1 stiffer (docs/scenarios.md)
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
supervisor: {response: none}   # the thesis's PD is the no-FDI baseline (claim (c), docs/control.md)
output: {rerun: false}
