"""What a finished run or set of runs means: metrics, the run table, calibration, the
thesis's tables and comparisons, and the tolerance block."""
