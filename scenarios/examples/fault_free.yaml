# Fault-free run of anat5 (the five joints of the thesis's FDI/FTC chapters).
# Look at: tracking of the slow sines on q2-q5 and the lift holding its height;
# with encoder noise and a mismatched nominal model, the tracking error is what
# the PD (eq. 3.36) leaves, and no alarm should ever fire.
name: fault_free
robot: {model: anat5}
duration: 10.0
timestep: 0.001
seed: 1
reference:
  type: sine
  amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}
  frequency: 0.2
controller:
  type: pd
  kp: [2000.0, 5.8, 5.8, 5.8, 5.8]   # q1 carries the arm's weight: see docs/scenarios.md
  kd: [400.0, 4.2, 4.2, 4.2, 4.2]
