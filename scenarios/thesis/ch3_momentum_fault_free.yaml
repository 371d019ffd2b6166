# ch3_momentum, fault free, 40 s: generalized-momentum observer (De Luca & Mattone 2003; docs/observers.md), default tuning, residuals |r_j|, r = K (p - p0 - int(tau - beta + Mdot qd + r)) -> dtau_j.
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Calibrate: anat-mj calibrate scenarios/thesis/ch3_momentum_fault_free.yaml --runs 20 --seed0 1000 --rate 1e-5 --margin 1.2
# Look at: residual.* against threshold.* (no alarm.* may rise); the actuator scenarios of
# this scheme share ch3_momentum_fault_free.calibration.json.
name: ch3_momentum_fault_free
duration: 40.0
seed: 0
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: momentum}
  detector: {type: threshold, calibration: ch3_momentum_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
output: {rerun: false}
