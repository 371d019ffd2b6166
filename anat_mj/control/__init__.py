"""Controllers, by registry name (docs/control.md)."""

from anat_mj.control.computed_torque import ComputedTorqueController
from anat_mj.control.pd import PDController
from anat_mj.control.smc import SMC, SMCFTC
from anat_mj.control.stw_sosm import STWSOSM, STWSOSMFTC

CONTROLLERS = {
    "pd": PDController,
    "computed_torque": ComputedTorqueController,
    "smc_ftc": SMCFTC,
    "stw_sosm_ftc": STWSOSMFTC,
    "smc": SMC,
    "stw_sosm": STWSOSM,
}

__all__ = [
    "CONTROLLERS",
    "SMC",
    "SMCFTC",
    "STWSOSM",
    "STWSOSMFTC",
    "ComputedTorqueController",
    "PDController",
]
