"""Reading a text file for the readers of :mod:`viability.io`, with one-line errors."""

from __future__ import annotations

from pathlib import Path

from viability.errors import DescriptionError


def read_text(path: str | Path, missing: str, reading: str,
              error: type[DescriptionError] = DescriptionError) -> tuple[Path, str]:
    """``(path, its UTF-8 text)``, or ``error`` naming the file.

    Args:
        path: The file.
        missing: The message's start when the file is absent (``"URDF file"``: "URDF file
            not found: PATH").
        reading: What is read, for an unreadable file ("PATH: cannot read READING: why").
        error: The error class raised.
    """
    p = Path(path)
    if not p.is_file():
        raise error(f"{missing} not found: {p}")
    try:
        return p, p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise error(f"{p}: cannot read {reading}: {e}") from e
