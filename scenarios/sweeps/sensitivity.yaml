# Detection against fault magnitude and encoder noise, for each observer.
# A sensor bias on q3 (sensor_bias example, shortened to 4 s, fault at 2 s) seen by
# each registered observer (GOS bank), with one fixed threshold on every residual so
# the observers are compared on equal terms (the example's calibrated thresholds are
# for STW-TOSM's residuals only; roc.yaml sweeps the threshold). 4 observers x 4 magnitudes x 3 noise levels x 3
# seeds = 144 runs.
#   anat-mj sweep scenarios/sweeps/sensitivity.yaml && anat-mj report sweeps/sensitivity
name: sensitivity
base: ../examples/sensor_bias.yaml
set:
  duration: 4.0
  faults[0].onset: 2.0
  fdi.detector.calibration: null
  fdi.detector.threshold: 0.01
  fdi.detector.startup: 1.0
  output.settling_time: 1.0
  output.rerun: false
grid:
  fdi.observer.type: [hgo, hgo_exp, stw_uio, stw_tosmo]
  faults[0].magnitude: [0.005, 0.01, 0.02, 0.05]
  sensors.noise_std: [0.0, 0.0005, 0.002]
seeds: 3
group_by: [fdi.observer.type, "faults[0].magnitude"]
