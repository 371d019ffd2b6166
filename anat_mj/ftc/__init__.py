"""The response policy: what is done once the FDI banks isolate a fault.

The supervisor (:mod:`~anat_mj.ftc.supervisor`: responses, arbitration, guards, the
event log), the sensor-fault identification from a reading's jump
(:mod:`~anat_mj.ftc.identify`), the feedback hold across such a jump
(:mod:`~anat_mj.ftc.jump_hold`) and the total actuator-failure test
(:mod:`~anat_mj.ftc.total_failure`). Detection itself (residual thresholds,
persistence, isolation) is :mod:`anat_mj.fdi`. See docs/fault-tolerance.md.
"""

from __future__ import annotations

from anat_mj.ftc.identify import SensorFaultEstimate, identify_sensor_fault
from anat_mj.ftc.jump_hold import JumpHold
from anat_mj.ftc.supervisor import BankInfo, Supervisor
from anat_mj.ftc.total_failure import ActuationMonitor, TotalFailureTest

__all__ = [
    "ActuationMonitor",
    "BankInfo",
    "JumpHold",
    "SensorFaultEstimate",
    "Supervisor",
    "TotalFailureTest",
    "identify_sensor_fault",
]
