"""Recorders: finished run columns to timeseries.parquet, summary.json and run.rrd."""
