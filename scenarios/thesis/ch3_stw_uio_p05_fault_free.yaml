# ch3_stw_uio_p05, fault free, 40 s: super-twisting UIO (eqs. 3.54-3.62) with the filter p = 0.5 s (eq. 3.61; default 0.2 s), DOS, fault residuals |dtau^_j| = |M(y) z_eq,j|.
# Default encoder noise and model mismatch; zero initial conditions (q1 at home 0.9 m).
# Calibrate: anat-mj calibrate scenarios/thesis/ch3_stw_uio_p05_fault_free.yaml --runs 20 --seed0 1000 --rate 1e-5 --margin 1.2
# Look at: residual.* against threshold.* (no alarm.* may rise); the actuator scenarios of
# this scheme share ch3_stw_uio_p05_fault_free.calibration.json.
name: ch3_stw_uio_p05_fault_free
duration: 40.0
seed: 0
robot: {model: anat5}
initial: {q: {q1: 0.9, q2: 0.0, q3: 0.0, q4: 0.0, q5: 0.0}}
reference: {type: sine, amplitude: {q2: 0.3, q3: 0.2, q4: 0.2, q5: 0.2}, frequency: 0.1}
fdi:
  observer: {type: stw_uio, scheme: dos, residual: fault, filter_tau: 0.5}
  detector: {type: threshold, calibration: ch3_stw_uio_p05_fault_free.calibration.json, persistence: 0.02, startup: 1.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
output: {rerun: false}
