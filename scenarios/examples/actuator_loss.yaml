# Half of q2's torque is lost from t = 4 s (loss of effectiveness 0.5).
# Look at: tau_act.q2 at half of tau_cmd.q2 after 4 s, and the PD working harder
# (larger tau_cmd.q2, larger tracking error on q2) to follow the same sine.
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
controller:
  type: pd
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]   # q1 carries the arm's weight: see docs/scenarios.md
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
