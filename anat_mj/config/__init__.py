"""What a run is asked to do: the scenario schema, its YAML reader, parameter checks,
run-size limits and calibration fingerprints."""
