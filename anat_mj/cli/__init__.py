"""The ``anat-mj`` command line: :mod:`anat_mj.cli.main` (the entry point and the run,
model, plot, replay and calibrate commands), :mod:`anat_mj.cli.sweep` (sweep and sweep
report) and :mod:`anat_mj.cli.common` (what they share)."""
