"""ament_python package flexlink_sim."""

import sys
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

# build helpers (flexlink_common.build): the sibling packages' sources first on the path,
# so a fresh workspace builds before any of them is installed
_here = Path(__file__).resolve().parent
sys.path[:0] = [str(_here), *(str(p) for p in sorted(_here.parent.glob("flexlink_*")))]
from flexlink_common.build import package_version, param_files  # noqa: E402
from flexlink_sim.plant_params import PARAM_FILES, USAGE  # noqa: E402

package_name = "flexlink_sim"

setup(
    name=package_name,
    version=package_version(_here),
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config",
         sorted(glob("config/*.yaml")) + param_files(_here, PARAM_FILES, USAGE)),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg)
    zip_safe=True,
    maintainer="flexlink developers",
    maintainer_email="dev@flexlink.invalid",
    description=(
        "Rotary flexible link: PDE plant model (finite differences and exact "
        "ZOH step), sensors, and the plant node."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "plant = flexlink_sim.plant_node:main",
            "open_loop = flexlink_sim.open_loop:main",
        ],
    },
)
