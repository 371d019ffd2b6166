"""The closed loop: the stage interfaces, the registry of stage names, the references,
the one builder of a run and the runner that steps it."""
