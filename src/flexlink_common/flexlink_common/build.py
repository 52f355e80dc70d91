"""What every package's setup.py needs at build time; no rclpy.

* :func:`package_version`: the version from the package's own package.xml (the one place a
  version is written; every package of the repository carries the same one);
* :func:`param_files`: the package's shipped parameter files, written from the code's
  defaults (:mod:`flexlink_common.param_file`), as setup.py ``data_files`` paths.
"""

from __future__ import annotations

import re
from pathlib import Path

from .param_file import ParamFile, write_files

GENERATED = "generated"  # beside setup.py, not in git


def package_version(package_dir: str | Path) -> str:
    text = (Path(package_dir) / "package.xml").read_text(encoding="utf-8")
    m = re.search(r"<version>\s*([^<\s]+)\s*</version>", text)
    if m is None:
        raise ValueError(f"{package_dir}/package.xml has no <version>")
    return m.group(1)


def param_files(package_dir: str | Path, files: list[ParamFile], usage: str = "") -> list[str]:
    """Write ``files`` into <package_dir>/generated/ and return their paths relative to it."""
    root = Path(package_dir)
    paths = write_files(root / GENERATED, files, usage)
    return [str(Path(p).relative_to(root)) for p in paths]
