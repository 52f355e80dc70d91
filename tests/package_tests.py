"""Which package's `colcon test` runs a test file of this suite.

The suite lives in tests/ (one harness, one conftest); each package's setup.cfg points
pytest at it (``[tool:pytest] testpaths = ../../tests``, ``flexlink_package = <name>``), and
conftest.py keeps, of the files, those of that package: a file belongs to the last package,
in dependency order, that it names (an import, or an executable's package). So every file is
run by exactly one package's ``colcon test``, a new file included without a list to edit.
"""

from __future__ import annotations

import re
from pathlib import Path

ORDER = ("flexlink_common", "flexlink_sim", "flexlink_faults", "flexlink_control",
         "flexlink_study", "flexlink_record", "flexlink_hardware", "flexlink_campaign",
         "flexlink_bringup")
"""Every package, each after the packages it depends on (test_packaging checks it)."""

_NAME = re.compile(r"\b(" + "|".join(ORDER) + r")\b")


def package_of(path: str | Path) -> str:
    """The package whose `colcon test` runs this test file (flexlink_bringup: none named)."""
    named = set(_NAME.findall(Path(path).read_text(encoding="utf-8", errors="replace")))
    return max(named, key=ORDER.index) if named else ORDER[-1]
