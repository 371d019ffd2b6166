"""The small C libraries of anat-mj, compiled with the system C compiler on first use
(:mod:`anat_mj.native.compiled`). The lowest floor of the package: it imports nothing
of anat_mj, so the model, the plant and the stages may all use it."""

from anat_mj.native.compiled import enabled, load_library

__all__ = ["enabled", "load_library"]
