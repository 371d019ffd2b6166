"""Which tests need anat-mj's C build, and when they are skipped.

A test that exercises the C libraries themselves (their build, their layout, the C
hooks against the Python callbacks) is skipped where no C compiler is found
(``compiler()``: ``$CC``, else ``cc``, else ``gcc``, that runs ``--version``) and no
library is in the cache, or where ``ANAT_MJ_NATIVE=0`` turns them off, with the reason.
Under ``CI=true`` nothing is skipped: CI installs gcc, and a missing compiler must fail
these tests there. A working compiler that fails to build a library is never a skip.
"""

from __future__ import annotations

import os

import pytest


def why_no_c_build() -> str | None:
    """Why the C hooks are not built here (None: they are, or they must be)."""
    from anat_mj.native.compiled import compiler, enabled
    from anat_mj.plant.native import native_status

    if os.environ.get("CI", "").lower() in ("true", "1"):
        return None
    if not enabled():
        return "ANAT_MJ_NATIVE=0 turns the C libraries off"
    if native_status().startswith("native"):
        return None
    cc, why = compiler()
    return why if cc is None else None


def needs_c_build() -> pytest.MarkDecorator:
    """``pytest.mark.skipif`` for a test of the C build (see the module's docstring)."""
    why = why_no_c_build()
    return pytest.mark.skipif(why is not None, reason=f"needs the C build: {why}")
