"""What a maintainer expects of the repository: one license, one version, the changelog."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = sorted(p for p in (ROOT / "src").glob("flexlink_*") if (p / "package.xml").exists())


def _xml(pkg: Path, tag: str) -> str:
    m = re.search(rf"<{tag}>\s*([^<]+?)\s*</{tag}>", (pkg / "package.xml").read_text())
    assert m, f"{pkg.name}/package.xml has no <{tag}>"
    return m.group(1)


def test_every_package_is_licensed_as_the_repository():
    assert "Apache License" in (ROOT / "LICENSE").read_text()
    assert "Version 2.0" in (ROOT / "LICENSE").read_text()
    assert PACKAGES
    for pkg in PACKAGES:
        assert _xml(pkg, "license") == "Apache-2.0", pkg.name
        assert 'version="0.1.0"' not in (pkg / "setup.py").read_text()
        assert "package_version(_here)" in (pkg / "setup.py").read_text(), pkg.name


def test_one_version_and_the_changelog_names_it():
    versions = {pkg.name: _xml(pkg, "version") for pkg in PACKAGES}
    assert len(set(versions.values())) == 1, versions
    version = next(iter(versions.values()))
    assert re.search(rf"^## {re.escape(version)} ", (ROOT / "CHANGELOG.md").read_text(), re.M)


def test_pre_commit_runs_the_ci_tools():
    text = (ROOT / ".pre-commit-config.yaml").read_text()
    assert ".venv/bin/ruff check" in text and ".venv/bin/mypy" in text
    assert "mypy" in (ROOT / "scripts" / "test.sh").read_text()
