# triangle_fault_free with a post beside the trunk: a sphere of radius 3 cm at
# (0.28, 0.10, 0.90) m, outside the elbow, where the fault-free sweep of the trunk's
# links passes 8.6 mm inside it. The IK (ik.avoid_obstacles, the default) keeps the
# trunk clear with its redundancy while the tool traces the same triangle; with
# ik: {avoid_obstacles: false} the same path collides (docs/task.md). The obstacle is
# a collision geom of the plant's model and of the nominal model.
name: triangle_obstacle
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
scene:
  obstacles:
    - {type: sphere, name: post, center: [0.28, 0.10, 0.90], radius: 0.03}
controller: {type: computed_torque, kp: 400.0, kd: 40.0}
output: {rerun: false}
