"""Observers of thesis chapters 3 and 4, as vectorised banks (DOS or GOS), and the
generalized-momentum residual (``momentum``, De Luca & Mattone 2003), and an extended
Kalman filter's innovation test (``kalman``).

``OBSERVERS`` maps the scenario names to the classes; see docs/observers.md.
"""

from __future__ import annotations

from anat_mj.observers.bank import BankObserver
from anat_mj.observers.gains import (
    exp_hgo_gain,
    exp_hgo_s_matrix,
    hgo_scaled_gains,
    vandermonde_gains,
)
from anat_mj.observers.hgo import ExponentialHighGainObserver, HighGainObserver
from anat_mj.observers.kalman import KalmanObserver
from anat_mj.observers.learned import LearnedObserver
from anat_mj.observers.momentum import MomentumObserver
from anat_mj.observers.sliding import SuperTwistingTOSMO, SuperTwistingUIO
from anat_mj.stages import Observer

OBSERVERS: dict[str, type[Observer]] = {
    "hgo": HighGainObserver,
    "hgo_exp": ExponentialHighGainObserver,
    "stw_uio": SuperTwistingUIO,
    "stw_tosmo": SuperTwistingTOSMO,
    "momentum": MomentumObserver,
    "kalman": KalmanObserver,
    "learned": LearnedObserver,
}

__all__ = [
    "OBSERVERS",
    "BankObserver",
    "ExponentialHighGainObserver",
    "HighGainObserver",
    "KalmanObserver",
    "LearnedObserver",
    "MomentumObserver",
    "SuperTwistingTOSMO",
    "SuperTwistingUIO",
    "exp_hgo_gain",
    "exp_hgo_s_matrix",
    "hgo_scaled_gains",
    "vandermonde_gains",
]
