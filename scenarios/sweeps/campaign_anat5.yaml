# Fault campaign over every fault mode of anat5: every joint's encoder (the seven sensor
# types), every joint's actuator (the five actuator types), every joint's mechanics
# (friction, frictionloss, locked) and the tool's payload, one abrupt fault per run,
# plus one fault-free run: 77 runs of 1.5 s, one seed. `anat-mj report` on it gives a
# coverage matrix with no NOT EXECUTED cell (tests/test_coverage.py runs it).
#   anat-mj sweep scenarios/sweeps/campaign_anat5.yaml -j 2
#   anat-mj report sweeps/campaign_anat5      (report/report.md, report.json, coverage.png)
# The two FDI banks of mixed_faults.yaml: GOS STW-TOSM for sensor faults, the
# generalised momentum for actuator and component faults, with their calibration.
# output.settling_time equals the onset, so the fault-free run's tracking RMSE covers
# the same window, t >= 1 s, as each faulty run's post-fault RMSE: that is what
# 'tolerated' (post-fault RMSE of the faulty joint <= 2x the fault-free run's) needs.
# Magnitudes in the fault menu's units (docs/faults.md); q1 is the lift (m, N).
name: campaign_anat5
base: ../examples/mixed_faults.yaml
set:
  duration: 1.5
  output.settling_time: 1.0
  output.baseline: false
  output.rerun: false
grid:
  faults:
    - []   # the fault-free reference of 'tolerated' (same seed and window)
    - [{target: sensor, joint: q1, type: bias, magnitude: 0.05, onset: 1.0}]
    - [{target: sensor, joint: q1, type: scale, magnitude: 0.1, onset: 1.0}]
    - [{target: sensor, joint: q1, type: stuck, onset: 1.0}]
    - [{target: sensor, joint: q1, type: constant, magnitude: 0.6, onset: 1.0}]
    - [{target: sensor, joint: q1, type: noise, magnitude: 0.01, onset: 1.0}]
    - [{target: sensor, joint: q1, type: delay, magnitude: 0.02, onset: 1.0}]
    - [{target: sensor, joint: q1, type: garbage, onset: 1.0}]
    - [{target: sensor, joint: q2, type: bias, magnitude: 0.05, onset: 1.0}]
    - [{target: sensor, joint: q2, type: scale, magnitude: 0.1, onset: 1.0}]
    - [{target: sensor, joint: q2, type: stuck, onset: 1.0}]
    - [{target: sensor, joint: q2, type: constant, magnitude: 0.0, onset: 1.0}]
    - [{target: sensor, joint: q2, type: noise, magnitude: 0.01, onset: 1.0}]
    - [{target: sensor, joint: q2, type: delay, magnitude: 0.02, onset: 1.0}]
    - [{target: sensor, joint: q2, type: garbage, onset: 1.0}]
    - [{target: sensor, joint: q3, type: bias, magnitude: 0.05, onset: 1.0}]
    - [{target: sensor, joint: q3, type: scale, magnitude: 0.1, onset: 1.0}]
    - [{target: sensor, joint: q3, type: stuck, onset: 1.0}]
    - [{target: sensor, joint: q3, type: constant, magnitude: 0.0, onset: 1.0}]
    - [{target: sensor, joint: q3, type: noise, magnitude: 0.01, onset: 1.0}]
    - [{target: sensor, joint: q3, type: delay, magnitude: 0.02, onset: 1.0}]
    - [{target: sensor, joint: q3, type: garbage, onset: 1.0}]
    - [{target: sensor, joint: q4, type: bias, magnitude: 0.05, onset: 1.0}]
    - [{target: sensor, joint: q4, type: scale, magnitude: 0.1, onset: 1.0}]
    - [{target: sensor, joint: q4, type: stuck, onset: 1.0}]
    - [{target: sensor, joint: q4, type: constant, magnitude: 0.0, onset: 1.0}]
    - [{target: sensor, joint: q4, type: noise, magnitude: 0.01, onset: 1.0}]
    - [{target: sensor, joint: q4, type: delay, magnitude: 0.02, onset: 1.0}]
    - [{target: sensor, joint: q4, type: garbage, onset: 1.0}]
    - [{target: sensor, joint: q5, type: bias, magnitude: 0.05, onset: 1.0}]
    - [{target: sensor, joint: q5, type: scale, magnitude: 0.1, onset: 1.0}]
    - [{target: sensor, joint: q5, type: stuck, onset: 1.0}]
    - [{target: sensor, joint: q5, type: constant, magnitude: 0.0, onset: 1.0}]
    - [{target: sensor, joint: q5, type: noise, magnitude: 0.01, onset: 1.0}]
    - [{target: sensor, joint: q5, type: delay, magnitude: 0.02, onset: 1.0}]
    - [{target: sensor, joint: q5, type: garbage, onset: 1.0}]
    - [{target: actuator, joint: q1, type: loss_of_effectiveness, magnitude: 0.5, onset: 1.0}]
    - [{target: actuator, joint: q1, type: bias, magnitude: 50.0, onset: 1.0}]
    - [{target: actuator, joint: q1, type: stuck, onset: 1.0}]
    - [{target: actuator, joint: q1, type: float, onset: 1.0}]
    - [{target: actuator, joint: q1, type: saturation, magnitude: 100.0, onset: 1.0}]
    - [{target: actuator, joint: q2, type: loss_of_effectiveness, magnitude: 0.5, onset: 1.0}]
    - [{target: actuator, joint: q2, type: bias, magnitude: 1.0, onset: 1.0}]
    - [{target: actuator, joint: q2, type: stuck, onset: 1.0}]
    - [{target: actuator, joint: q2, type: float, onset: 1.0}]
    - [{target: actuator, joint: q2, type: saturation, magnitude: 5.0, onset: 1.0}]
    - [{target: actuator, joint: q3, type: loss_of_effectiveness, magnitude: 0.5, onset: 1.0}]
    - [{target: actuator, joint: q3, type: bias, magnitude: 1.0, onset: 1.0}]
    - [{target: actuator, joint: q3, type: stuck, onset: 1.0}]
    - [{target: actuator, joint: q3, type: float, onset: 1.0}]
    - [{target: actuator, joint: q3, type: saturation, magnitude: 1.0, onset: 1.0}]
    - [{target: actuator, joint: q4, type: loss_of_effectiveness, magnitude: 0.5, onset: 1.0}]
    - [{target: actuator, joint: q4, type: bias, magnitude: 1.0, onset: 1.0}]
    - [{target: actuator, joint: q4, type: stuck, onset: 1.0}]
    - [{target: actuator, joint: q4, type: float, onset: 1.0}]
    - [{target: actuator, joint: q4, type: saturation, magnitude: 1.0, onset: 1.0}]
    - [{target: actuator, joint: q5, type: loss_of_effectiveness, magnitude: 0.5, onset: 1.0}]
    - [{target: actuator, joint: q5, type: bias, magnitude: 1.0, onset: 1.0}]
    - [{target: actuator, joint: q5, type: stuck, onset: 1.0}]
    - [{target: actuator, joint: q5, type: float, onset: 1.0}]
    - [{target: actuator, joint: q5, type: saturation, magnitude: 1.0, onset: 1.0}]
    - [{target: component, joint: q1, type: friction, magnitude: 100.0, onset: 1.0}]
    - [{target: component, joint: q1, type: frictionloss, magnitude: 20.0, onset: 1.0}]
    - [{target: component, joint: q1, type: locked, onset: 1.0}]
    - [{target: component, joint: q2, type: friction, magnitude: 1.0, onset: 1.0}]
    - [{target: component, joint: q2, type: frictionloss, magnitude: 0.5, onset: 1.0}]
    - [{target: component, joint: q2, type: locked, onset: 1.0}]
    - [{target: component, joint: q3, type: friction, magnitude: 1.0, onset: 1.0}]
    - [{target: component, joint: q3, type: frictionloss, magnitude: 0.5, onset: 1.0}]
    - [{target: component, joint: q3, type: locked, onset: 1.0}]
    - [{target: component, joint: q4, type: friction, magnitude: 1.0, onset: 1.0}]
    - [{target: component, joint: q4, type: frictionloss, magnitude: 0.5, onset: 1.0}]
    - [{target: component, joint: q4, type: locked, onset: 1.0}]
    - [{target: component, joint: q5, type: friction, magnitude: 1.0, onset: 1.0}]
    - [{target: component, joint: q5, type: frictionloss, magnitude: 0.5, onset: 1.0}]
    - [{target: component, joint: q5, type: locked, onset: 1.0}]
    - [{target: component, type: payload, magnitude: 1.0, onset: 1.0}]
group_by: [status]
