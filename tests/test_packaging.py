"""Every package declares what its code imports (so rosdep brings it in on a real install),
what its setup.py needs at build time, and every package it starts; colcon finds and tests
the packages from ros2_ws/ with no extra options."""

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from package_tests import ORDER, package_of
from ros_harness import ROOT

SRC = ROOT / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").is_file())

ROS_PACKAGES = {"rclpy", "rcl_interfaces", "sensor_msgs", "std_msgs", "visualization_msgs",
                "rosgraph_msgs", "builtin_interfaces", "std_srvs", "lifecycle_msgs",
                "ament_index_python", "launch", "launch_ros", "rosidl_runtime_py",
                "geometry_msgs", "rosbag2_py", "rpyutils"}
"""Python modules that are ROS packages of the same name."""
ROSDEP_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
               "matplotlib": "python3-matplotlib", "zstandard": "python3-zstandard",
               "lz4": "python3-lz4", "pytest": "python3-pytest", "setuptools":
               "python3-setuptools", "psutil": "python3-psutil", "dask": "python3-dask",
               "cma": "python3-cma", "websockets": "python3-websockets"}
"""Third-party modules and their rosdep keys (rosdistro's rosdep/python.yaml)."""
PIP_ONLY = {"mcap", "mcap_ros2", "foxglove", "rosbags", "pyarrow"}
"""No rosdep key: installed from PyPI (requirements.txt), as the package.xml says."""
VENDOR = {"quanser"}
"""A vendor's SDK (its own installer), as the package.xml says."""
RUNTIME = {"exec_depend", "depend"}
BUILD = {"build_depend", "buildtool_depend", "depend"}


def declared(package: str) -> dict[str, set[str]]:
    root = ET.parse(SRC / package / "package.xml").getroot()
    out: dict[str, set[str]] = {}
    for el in root:
        if el.tag.endswith("depend"):
            out.setdefault(el.tag, set()).add((el.text or "").strip())
    return out


def _names(tree: ast.AST, top_level_only: bool) -> set[str]:
    """Top-level module names imported (at module level only, if asked)."""
    out: set[str] = set()
    nodes = ast.walk(tree) if not top_level_only else _module_level(tree)
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.add(node.module)
    return out


def _module_level(tree: ast.AST):
    stack = list(getattr(tree, "body", []))
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            continue
        yield node
        for field in ("body", "orelse", "handlers", "finalbody"):
            stack.extend(getattr(node, field, []) or [])


def _module_file(module: str) -> Path | None:
    parts = module.split(".")
    for candidate in (SRC / parts[0] / Path(*parts).with_suffix(".py"),
                      SRC / parts[0] / Path(*parts) / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def requirement(module: str) -> str | None:
    """The dependency a module import needs, or None (the standard library)."""
    top = module.split(".")[0]
    if top in sys.stdlib_module_names or top == "__future__":
        return None
    if top in PACKAGES or top in ROS_PACKAGES:
        return top
    if top in ROSDEP_KEYS:
        return ROSDEP_KEYS[top]
    if top in PIP_ONLY:
        return "pip:" + top
    if top in VENDOR:
        return "vendor:" + top
    return "unknown:" + top


def package_sources(package: str) -> list[Path]:
    base = SRC / package
    return sorted([*(base / package).rglob("*.py"), *(base / "launch").glob("*.py")])


def runtime_needs(package: str) -> set[str]:
    """What the package's code imports, and every flexlink package it names as a string
    constant (an executable it starts, a share/ file it reads)."""
    needs: set[str] = set()
    for path in package_sources(package):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        needs |= {r for r in map(requirement, _names(tree, False)) if r}
        needs |= {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
                  and isinstance(n.value, str) and n.value in PACKAGES}
    return needs - {package}


def build_needs(package: str) -> set[str]:
    """What setup.py imports at build time, following the flexlink modules it imports."""
    needs: set[str] = set()
    todo, seen = [SRC / package / "setup.py"], set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for module in _names(ast.parse(path.read_text(encoding="utf-8")), True):
            r = requirement(module)
            if r:
                needs.add(r)
            f = _module_file(module) if module.split(".")[0] in PACKAGES else None
            if f is not None:
                todo.append(f)
                for i in range(1, module.count(".") + 1):  # parent packages run first
                    parent = _module_file(module.rsplit(".", i)[0])
                    if parent is not None:
                        todo.append(parent)
    return needs - {package}


@pytest.mark.parametrize("package", PACKAGES)
def test_every_import_is_a_declared_dependency(package):
    deps = declared(package)
    runtime = set().union(*(deps.get(t, set()) for t in RUNTIME))
    needs = runtime_needs(package)
    unknown = sorted(n for n in needs if n.startswith("unknown:"))
    assert not unknown, f"{package}: no rosdep key known for {unknown} (add it to ROSDEP_KEYS)"
    missing = sorted(n for n in needs if ":" not in n and n not in runtime)
    assert not missing, f"{package}/package.xml: add <exec_depend> for {missing}"
    pip = sorted(n[4:] for n in needs if n.startswith("pip:"))
    xml = (SRC / package / "package.xml").read_text(encoding="utf-8")
    for n in needs:
        if n.startswith("vendor:"):
            assert n[7:] in xml, (package, n)
    requirements = (ROOT / "requirements.txt").read_text(encoding="utf-8").lower()
    for module in pip:  # said in the manifest, pinned in requirements.txt
        assert module.replace("_", "-") in xml.replace("_", "-"), (package, module)
        assert module.replace("_", "-") in requirements.replace("_", "-"), module


@pytest.mark.parametrize("package", PACKAGES)
def test_what_setup_py_imports_is_a_build_dependency(package):
    deps = declared(package)
    build = set().union(*(deps.get(t, set()) for t in BUILD))
    missing = sorted(n for n in build_needs(package) if ":" not in n and n not in build)
    assert not missing, f"{package}/package.xml: add <build_depend> for {missing}"


def test_the_scan_sees_the_known_gaps():
    """The imports issue 10 found undeclared are found by the scan (flexlink_control's
    ament_index_python went with its gains file, flexlink_record's flexlink_sim import with
    issue 12: those are now flexlink_study's and a string constant)."""
    assert {"flexlink_common", "flexlink_record"} <= runtime_needs("flexlink_bringup")
    assert "python3-matplotlib" in runtime_needs("flexlink_study")
    assert {"python3-numpy", "python3-yaml"} <= runtime_needs("flexlink_record")
    assert "ament_index_python" in runtime_needs("flexlink_study")
    assert "flexlink_common" in build_needs("flexlink_sim")


def test_package_order_follows_the_dependencies():
    """tests/package_tests.ORDER: each package after every flexlink package it needs."""
    assert sorted(ORDER) == PACKAGES
    for package in PACKAGES:
        deps = set().union(*declared(package).values())
        for dep in deps & set(PACKAGES):
            assert ORDER.index(dep) < ORDER.index(package), (package, dep)


def test_every_test_file_is_run_by_one_package():
    files = sorted((ROOT / "tests").glob("test_*.py"))
    owners = {f.name: package_of(f) for f in files}
    assert set(owners.values()) <= set(PACKAGES)
    assert owners["test_runner.py"] == "flexlink_bringup"
    assert owners["test_faults.py"] == "flexlink_faults"
    for package in PACKAGES:  # each package's colcon test is configured to select them
        cfg = (SRC / package / "setup.cfg").read_text(encoding="utf-8")
        assert "testpaths = ../../tests" in cfg and f"flexlink_package = {package}" in cfg
        assert '"test": ["pytest"]' in (SRC / package / "setup.py").read_text()


def test_colcon_finds_the_packages_from_the_workspace():
    """A plain `colcon build` in ros2_ws/ (colcon_defaults.yaml: base-paths ../src)."""
    import subprocess

    out = subprocess.run([sys.executable, "-m", "colcon", "list", "--names-only"],
                         cwd=ROOT / "ros2_ws", capture_output=True, text=True, timeout=60)
    if out.returncode != 0 and "No module named colcon" in out.stderr:
        pytest.skip("colcon is not installed")
    assert sorted(out.stdout.split()) == PACKAGES, out.stderr


def test_colcon_test_runs_the_packages_tests(tmp_path):
    """Issue 10.5: `colcon test` ran `python -m unittest` on nothing ("Summary: 0 tests");
    now a package's colcon test runs its files of the suite, and test-result shows them."""
    import subprocess

    owned = [f for f in sorted((ROOT / "tests").glob("test_*.py"))
             if package_of(f) == "flexlink_common"]
    assert owned, "flexlink_common has no test file of its own"
    base = ["--log-base", str(tmp_path / "log")]
    run = subprocess.run([sys.executable, "-m", "colcon", *base, "test", "--packages-select",
                          "flexlink_common", "--test-result-base", str(tmp_path / "results"),
                          "--event-handlers", "console_direct-"], cwd=ROOT / "ros2_ws",
                         capture_output=True, text=True, timeout=600)
    if run.returncode != 0 and "No module named colcon" in run.stderr:
        pytest.skip("colcon is not installed")
    assert run.returncode == 0, run.stdout + run.stderr
    result = subprocess.run([sys.executable, "-m", "colcon", *base, "test-result",
                             "--test-result-base", str(tmp_path / "results"), "--all"],
                            cwd=ROOT / "ros2_ws", capture_output=True, text=True, timeout=60)
    summary = [ln for ln in result.stdout.splitlines() if ln.startswith("Summary:")]
    assert summary and not summary[0].startswith("Summary: 0 tests"), result.stdout
    assert " 0 errors, 0 failures" in summary[0], result.stdout
