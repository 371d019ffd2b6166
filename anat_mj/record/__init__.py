"""Recorders: finished run columns to timeseries.parquet, summary.json and run.rrd,
and the run's metrics from those columns (``metrics.py``, docs/metrics.md)."""
