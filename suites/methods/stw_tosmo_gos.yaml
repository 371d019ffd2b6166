# The super-twisting third-order sliding-mode observers in the generalized observer
# scheme of chapter 4 (GOS, sensor isolation, output residuals), with the threshold
# detector of its thesis runs, calibrated by the benchmark on the suite's fault-free
# train seeds.
name: stw_tosmo_gos
kind: detector
fdi:
  observer: {type: stw_tosmo, scheme: gos, residual: output}
  detector: {type: threshold, persistence: 0.005, startup: 1.0}
