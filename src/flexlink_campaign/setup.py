"""ament_python package flexlink_campaign."""

import sys
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

# build helpers (flexlink_common.build): the sibling packages' sources first on the path,
# so a fresh workspace builds before any of them is installed
_here = Path(__file__).resolve().parent
sys.path[:0] = [str(_here), *(str(p) for p in sorted(_here.parent.glob("flexlink_*")))]
from flexlink_common.build import package_version  # noqa: E402

package_name = "flexlink_campaign"

setup(
    name=package_name,
    version=package_version(_here),
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    extras_require={"test": ["pytest"]},  # colcon test runs pytest (setup.cfg)
    maintainer="flexlink developers",
    maintainer_email="dev@flexlink.invalid",
    description=(
        "Fault campaigns: the batched closed loop, campaigns on Dask, CMA-ES gain "
        "design."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "campaign = flexlink_campaign.cli:main",
            "tune = flexlink_campaign.tune:main",
        ],
    },
)
