# The learned detector (anat_mj/observers/learned.py): logistic regression per joint on
# windowed features of the generalized-momentum residual, trained on fdi-anat5-v1's
# train split only by
#   python -m anat_mj.bench.train fdi-anat5-v1 --out suites/methods/learned.model.json -j 2
# (learned.model.json records the train seeds it read), with the threshold detector on
# its fault probabilities, calibrated by the benchmark on the fault-free train seeds.
name: learned
kind: detector
fdi:
  observer: {type: learned, model: learned.model.json}
  detector: {type: threshold, persistence: 0.02, startup: 1.0}
