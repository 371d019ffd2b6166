# anat7 traces a horizontal equilateral triangle of side 0.06 m (centred on the tool's
# initial position, z = 0.9072 m its height there) ten times at a mean speed of 5 cm/s
# (3.6 s a cycle). Side 0.1 m is not reachable with q2 braked inside the ±90° joint
# limits (docs/task.md, "Reachability"). The joint references are solved by
# differential IK in the loop (ik: pinv at 100 Hz; docs/task.md). The initial pose is
# bent (home, the straight arm, is singular); the tool approaches the first waypoint
# during the first 2 s. Default encoder noise and model mismatch.
# The momentum bank watches the actuators (no fault here: false alarms only).
name: triangle_fault_free
duration: 38.5
seed: 0
robot: {model: anat7}
initial: {q: {q1: 0.9, q2: 0.5, q3: -0.8, q4: -0.8, q5: 0.3, q6: 0.0, q7: 0.0}}
reference:
  type: tool_path
  waypoints: [[0.354718, -0.135843, 0.9072], [0.384718, -0.083881, 0.9072], [0.324718, -0.083881, 0.9072]]
  speed: 0.05
  cycles: 10
  start: 2.0
ik: {solver: pinv, rate: 100}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, calibration: triangle_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: computed_torque, kp: 400.0, kd: 40.0}
output: {rerun: false}
