# Half of q2's torque is lost from t = 4 s (loss of effectiveness 0.5).
# Look at: tau_act.q2 at half of tau_cmd.q2 after 4 s, the PD working harder (larger
# tau_cmd.q2, larger tracking error on q2) to follow the same sine, and the STW-UIO's
# torque-space residuals (DOS, table 3.2) with fhat.q2 following the lost torque.
# The lost torque peaks near 2 N·m, below the STW-UIO's fault-free noise floor at the
# default encoder noise (its tau2 residual reaches about 3.7 N·m without any fault):
# this fault goes undetected, which is the honest answer (docs/thesis-notes.md).
name: actuator_loss
robot: {model: anat5}
duration: 10.0
seed: 3
reference:
  type: sine
  amplitude: {q2: 0.4}
  frequency: 0.25
faults:
  - id: loe_q2
    target: actuator
    joint: q2
    type: loss_of_effectiveness
    magnitude: 0.5
    onset: 4.0
fdi:
  observer: {type: stw_uio, scheme: dos}
  # Thresholds from 20 fault-free seeded runs: anat-mj calibrate scenarios/examples/actuator_loss.yaml
  detector: {type: threshold, calibration: actuator_loss.calibration.json, startup: 1.0}
controller:
  type: pd
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]   # q1 carries the arm's weight: see docs/scenarios.md
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
