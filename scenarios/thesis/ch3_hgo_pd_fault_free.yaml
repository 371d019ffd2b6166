# ch3_hgo_pd, fault free, 40 s: HGO + PD of thesis 3.1.4.1, DOS, output residuals, observer started off the plant.
# Default encoder noise and model mismatch; the 3.1.4.1 initial conditions: plant q = (0.25+0.5 m, 0.75, 0.5, 1.25, 0.45), observer q^ = (1.25 m, 1.25, 0.25, 0.25, 0.75) (lift shifted into its range, see docs/thesis-notes.md).
# Calibrate: anat-mj calibrate scenarios/thesis/ch3_hgo_pd_fault_free.yaml --runs 20 --seed0 1000 --rate 1e-5 --margin 1.2
# Look at: residual.* against threshold.* (no alarm.* may rise); the sensor scenarios of
# this scheme share ch3_hgo_pd_fault_free.calibration.json.
name: ch3_hgo_pd_fault_free
duration: 40.0
seed: 0
robot: {model: anat5}
initial: {q: {q1: 0.75, q2: 0.75, q3: 0.5, q4: 1.25, q5: 0.45}}
reference: {type: hold}
fdi:
  observer: {type: hgo, scheme: dos, qhat0: [1.25, 1.25, 0.25, 0.25, 0.75]}
  detector: {type: threshold, calibration: ch3_hgo_pd_fault_free.calibration.json, persistence: 0.005, startup: 2.0}
controller: {type: pd, kp: [2000.0, 5.8, 5.8, 5.8, 5.8], kd: [400.0, 4.2, 4.2, 4.2, 4.2]}
output: {rerun: false}
