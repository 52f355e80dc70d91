"""ament_python package flexlink_record."""

import sys
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

# build helpers (flexlink_common.build): the sibling packages' sources first on the path,
# so a fresh workspace builds before any of them is installed
_here = Path(__file__).resolve().parent
sys.path[:0] = [str(_here), *(str(p) for p in sorted(_here.parent.glob("flexlink_*")))]
from flexlink_common.build import package_version, param_files  # noqa: E402
from flexlink_record.live_params import PARAM_FILES as LIVE_FILES  # noqa: E402
from flexlink_record.live_params import USAGE as LIVE_USAGE  # noqa: E402
from flexlink_record.recorder_params import PARAM_FILES, USAGE  # noqa: E402

package_name = "flexlink_record"

setup(
    name=package_name,
    version=package_version(_here),
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config",
         sorted(glob("config/*.yaml")) + param_files(_here, PARAM_FILES, USAGE)
         + param_files(_here, LIVE_FILES, LIVE_USAGE)),
        ("share/" + package_name + "/layouts", glob("layouts/*.json")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="flexlink developers",
    maintainer_email="dev@flexlink.invalid",
    description="MCAP recorder, replay and report of flexlink runs.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = flexlink_record.recorder_node:main",
            "replay = flexlink_record.replay_node:main",
            "report = flexlink_record.report:main",
            "live = flexlink_record.live_node:main",
        ],
    },
)
