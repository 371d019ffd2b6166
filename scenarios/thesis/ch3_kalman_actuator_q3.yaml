# ch3_kalman: an abrupt additive actuator bias of 2.0 N*m on q3 at 3.0 s, 10 s run.
# Extended Kalman filter on the nominal model (docs/observers.md), default tuning; residuals:
# the windowed normalised innovation in joint-force coordinates, one per joint, identity
# signature (isolates actuators). ch3_momentum_actuator_q3.yaml with the observer swapped:
# the two baselines on the same fault, loop and seeds (issue 25).
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Look at: the alarm.* columns after 3.0 s (only alarm.kalman.tau3 may rise); fhat.q3
# against tau_act.q3 - tau_cmd.q3.
name: ch3_kalman_actuator_q3
duration: 10.0
seed: 0
faults:
  - {id: actuator_bias_q3, target: actuator, joint: q3, type: bias, magnitude: 2.0, onset: 3.0}
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: kalman}
  detector: {type: threshold, calibration: ch3_kalman_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
# Detection and isolation only, as ch3_momentum_actuator_q3.yaml.
supervisor: {response: none}
output: {rerun: false}
