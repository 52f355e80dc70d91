"""A file a node will write at the end of its run, checked at its start; no rclpy."""

from __future__ import annotations

import os
from pathlib import Path


def check_writable(name: str, path: str) -> str:
    """``path`` ('' for none), or ValueError naming parameter ``name`` if it cannot be
    written: tried now (opened for appending, and removed again if it did not exist), so a
    run never ends with its samples lost to a missing directory or a permission."""
    if not path:
        return path
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"parameter {name}: {path} is a directory, not a file")
    existed = p.exists()
    try:
        with open(p, "ab"):
            pass
    except OSError as e:
        raise ValueError(f"parameter {name}: cannot write {path}: {e.strerror}") from None
    if not existed:
        os.unlink(p)
    return path
