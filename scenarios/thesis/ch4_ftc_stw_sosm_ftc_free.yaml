# Chapter 4 FTC run, fault-free reference for stw_sosm_ftc (docs/control.md).
# Noise and model mismatch are the defaults (on). Compare: anat-mj compare scenarios/thesis/ch4_ftc_*.yaml
name: ch4_ftc_stw_sosm_ftc_free
robot: {model: anat5}
duration: 40.0
timestep: 0.001
seed: 7
reference:
  type: sine
  amplitude: {q1: 0.05, q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}
  frequency: 0.1
fdi:
  observer: {type: stw_tosmo, scheme: dos, residual: fault}   # eq. 4.18, x2hat and z_eq per joint
  detector: {type: threshold, threshold: [30.0, 1.5, 1.5, 1.5, 1.5], persistence: 0.02, startup: 1.0}
controller:
  type: stw_sosm_ftc             # eqs. 4.29-4.32, gains from the measured epsilon_bar
output: {rerun: false}
