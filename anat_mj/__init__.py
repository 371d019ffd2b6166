"""anat-mj: a MuJoCo physics-in-the-loop testbench for fault detection and isolation
and fault-tolerant control of the modular ANAT manipulator."""

__version__ = "0.1.0"
