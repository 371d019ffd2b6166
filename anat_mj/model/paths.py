"""Where the checked-in MJCF files live, in a source checkout and in a wheel."""

from __future__ import annotations

from pathlib import Path

__all__ = ["models_dir", "modules_dir"]

_PACKAGE = Path(__file__).resolve().parents[1]


def models_dir() -> Path:
    """The directory holding ``modules/`` and the checked-in models.

    A wheel carries them as ``anat_mj/_models`` (see pyproject.toml); a source
    checkout or an editable install uses the repository's ``models/``.
    """
    bundled = _PACKAGE / "_models"
    if bundled.is_dir():
        return bundled
    return _PACKAGE.parent / "models"


def modules_dir() -> Path:
    return models_dir() / "modules"
