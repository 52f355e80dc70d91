"""The layering of the packages, checked on the source (no import is executed).

* The libraries never import rclpy or a ROS message package, directly or through another
  flexlink module: only the node adapters, the ROS plumbing of flexlink_common and the
  ROS tools (bringup, record) may.
* No package imports one above it: common → sim → faults → control → hardware / study →
  bringup → record → campaign.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

RANK = {"flexlink_common": 0, "flexlink_sim": 1, "flexlink_faults": 2, "flexlink_control": 3,
        "flexlink_hardware": 4, "flexlink_study": 4, "flexlink_bringup": 5,
        "flexlink_record": 6, "flexlink_campaign": 7}

ROS = ("rclpy", "rcl_interfaces", "builtin_interfaces", "rosgraph_msgs", "std_srvs", "launch",
       "launch_ros", "rosidl_runtime_py")
"""External top-level modules only ROS-side code may import (and every *_msgs package)."""

ROS_SIDE_PACKAGES = {"flexlink_bringup", "flexlink_record"}
ROS_SIDE_MODULES = {"flexlink_common.node_main", "flexlink_common.params", "flexlink_common.qos",
                    "flexlink_common.relay", "flexlink_common.topics",
                    "flexlink_common.counted_log",
                    # the campaign's bag writer and the command that hands it to the (pure)
                    # campaign libraries: a campaign's worst runs are written as bags
                    "flexlink_campaign.bags", "flexlink_campaign.cli"}


def modules() -> dict[str, Path]:
    out = {}
    for pkg_dir in sorted(SRC.glob("flexlink_*/flexlink_*")):
        if pkg_dir.is_dir():
            for f in sorted(pkg_dir.glob("*.py")):
                name = f"{pkg_dir.name}.{f.stem}" if f.stem != "__init__" else pkg_dir.name
                out[name] = f
    return out


MODULES = modules()


def is_ros_side(module: str) -> bool:
    return (module.split(".")[0] in ROS_SIDE_PACKAGES or module in ROS_SIDE_MODULES
            or module.endswith("_node"))


def is_ros_import(name: str) -> bool:
    top = name.split(".")[0]
    return top in ROS or top.endswith("_msgs") or top.endswith("_srvs")


@cache
def imports(module: str) -> frozenset[str]:
    """Every module ``module`` imports (anywhere in the file, lazily too), absolute."""
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    package = module if MODULES[module].stem == "__init__" else module.rsplit(".", 1)[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in MODULES)
    return frozenset(out)


def first_party(name: str) -> str | None:
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


@cache
def closure(module: str) -> frozenset[str]:
    seen, todo = set(), [module]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        for name in imports(m):
            fp = first_party(name)
            if fp is not None:
                todo.append(fp)
    return frozenset(seen)


def test_the_libraries_never_reach_rclpy_or_ros_messages():
    offenders = {}
    for module in MODULES:
        if is_ros_side(module):
            continue
        bad = sorted({f"{m} imports {name}" for m in closure(module) for name in imports(m)
                      if is_ros_import(name)})
        if bad:
            offenders[module] = bad
    assert not offenders, offenders


def test_no_package_imports_one_above_it():
    offenders = []
    for module in MODULES:
        pkg = module.split(".")[0]
        for name in imports(module):
            target = name.split(".")[0]
            if target in RANK and target != pkg and RANK[target] >= RANK[pkg]:
                offenders.append(f"{module} imports {name}")
    assert not offenders, offenders


def test_the_check_sees_a_violation():
    """The checks above are not vacuous: they do see the node adapters' rclpy."""
    assert is_ros_import("rclpy.node") and is_ros_import("sensor_msgs.msg")
    assert any(is_ros_import(n) for n in imports("flexlink_sim.plant_node"))
    assert "flexlink_sim.plant" in closure("flexlink_sim.plant_node")
    assert set(RANK) >= {p.name for p in SRC.glob("flexlink_*")}
