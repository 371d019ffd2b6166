# triangle_fault_free with the q4 actuator failing (float, docs/faults.md) at 16.7 s, in
# the fifth cycle (0.3 s after waypoint 0). The momentum bank isolates it; the
# supervisor finds that the
# actuator no longer responds to its command (a total failure), brakes q4 and
# freezes it in the IK, and the other joints carry the task (docs/task.md). Compare
# with supervisor: {response: none} (no brake, no re-solve) and the fault-free run.
name: triangle_float_q4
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
faults:
  - {id: actuator_float_q4, target: actuator, joint: q4, type: float, onset: 16.7}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, calibration: triangle_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: computed_torque, kp: 400.0, kd: 40.0}
output: {rerun: false}
