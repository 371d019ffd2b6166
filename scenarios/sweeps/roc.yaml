# Threshold against false alarms and detection (ROC), for each sensor-FDI observer.
# A 0.01 rad bias on the q3 encoder (sensor_bias example, shortened to 4 s, fault at
# 2 s, detector armed from 1 s) seen by each observer's GOS bank, with one fixed
# threshold on every output residual, swept over two decades. The fault-free second
# before onset gives the false alarm rate; the runs after onset give the detection rate.
# This is the fair comparison that one fixed threshold (sensitivity.yaml) is not: each
# observer is judged over its whole threshold range. 3 observers x 7 thresholds x
# 4 seeds = 84 runs.
#   anat-mj sweep scenarios/sweeps/roc.yaml && anat-mj report sweeps/roc
name: roc
base: ../examples/sensor_bias.yaml
set:
  duration: 4.0
  faults[0].onset: 2.0
  faults[0].magnitude: 0.01
  fdi.observer.scheme: gos
  fdi.detector.calibration: null
  fdi.detector.startup: 1.0
  output.settling_time: 1.0
  output.rerun: false
grid:
  fdi.observer.type: [hgo, hgo_exp, stw_tosmo]
  fdi.detector.threshold: [0.0001, 0.0002, 0.0003, 0.0005, 0.001, 0.002, 0.005]
seeds: 4
group_by: [fdi.observer.type, fdi.detector.threshold]
