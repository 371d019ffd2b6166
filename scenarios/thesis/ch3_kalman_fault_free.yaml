# ch3_kalman, fault free, 40 s: an extended Kalman filter on the nominal model (state q, qd;
# docs/observers.md), default tuning; residuals: per joint the windowed normalised innovation
# in joint-force coordinates, |s_j| sqrt((2 - a)/a), s <- (1 - a) s + a u_j / sqrt(Sigma_u,jj),
# u = M K_qd e / dt (a baseline of issue 25 beside ch3_momentum: the same closed loop and seeds).
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Calibrate: anat-mj calibrate scenarios/thesis/ch3_kalman_fault_free.yaml --runs 20 --seed0 1000 --rate 1e-5 --margin 1.2
# Look at: residual.* against threshold.* (no alarm.* may rise); the actuator scenario of
# this scheme shares ch3_kalman_fault_free.calibration.json.
name: ch3_kalman_fault_free
duration: 40.0
seed: 0
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: kalman}
  detector: {type: threshold, calibration: ch3_kalman_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
output: {rerun: false}
