# ch3_hgo_exp, fault free, 40 s: exponential HGO (S_theta, eqs. 3.32-3.35, theta = 40 /s), DOS, output residuals |y_j - q^_j|.
# Default encoder noise and model mismatch; zero initial conditions (q1 at its 0.9 m home: 0 m is outside the lift's range).
# Calibrate: anat-mj calibrate scenarios/thesis/ch3_hgo_exp_fault_free.yaml --runs 20 --seed0 1000 --rate 1e-5 --margin 1.2
# Look at: residual.* against threshold.* (no alarm.* may rise); the sensor scenarios of
# this scheme share ch3_hgo_exp_fault_free.calibration.json.
name: ch3_hgo_exp_fault_free
duration: 40.0
seed: 0
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: hgo_exp, scheme: dos, theta: 40.0}
  detector: {type: threshold, calibration: ch3_hgo_exp_fault_free.calibration.json, persistence: 0.005, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
output: {rerun: false}
