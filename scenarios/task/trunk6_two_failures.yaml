# A longer trunk ({trunk: 6}: lift q1, trunk q2-q7, wrist q8-q10) traces a horizontal
# equilateral triangle of side 0.1 m (centred on the tool's initial position) eight
# times at 5 cm/s (6 s a cycle), and loses two trunk motors: q3 floats at 14.5 s and q6
# is stuck at 26.5 s. Each is isolated by the momentum bank, found totally failed,
# braked and frozen in the IK; the six remaining joints carry the task (docs/task.md).
# With both frozen the triangle stays reachable (kinematic check in docs/task.md).
# Compare with supervisor: {response: none}.
name: trunk6_two_failures
duration: 50.5
seed: 0
robot: {trunk: 6}
initial: {q: {q1: 0.9, q2: 0.6, q3: -0.5, q4: -0.5, q5: -0.5, q6: -0.5, q7: -0.4, q8: 0.3, q9: 0.0, q10: 0.0}}
reference:
  type: tool_path
  waypoints: [[0.467364, -0.380702, 0.9072], [0.517364, -0.2941, 0.9072], [0.417364, -0.2941, 0.9072]]
  speed: 0.05
  cycles: 8
  start: 2.0
ik: {solver: pinv, rate: 100}
faults:
  - {id: actuator_float_q3, target: actuator, joint: q3, type: float, onset: 14.5}
  - {id: actuator_stuck_q6, target: actuator, joint: q6, type: stuck, onset: 26.5}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, calibration: trunk6_two_failures.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: computed_torque, kp: 400.0, kd: 40.0}
output: {rerun: false}
