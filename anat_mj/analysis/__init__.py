"""What a finished run or set of runs means: the run table, calibration, the thesis's
tables and comparisons, and the tolerance block (a run's own metrics are computed
with its summary, by :mod:`anat_mj.record.metrics`)."""
