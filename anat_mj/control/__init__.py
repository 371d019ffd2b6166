"""Controllers, by registry name."""

from anat_mj.control.pd import PDController

CONTROLLERS = {"pd": PDController}

__all__ = ["CONTROLLERS", "PDController"]
