"""ament_python package flexlink_record."""

from glob import glob

from setuptools import find_packages, setup

package_name = "flexlink_record"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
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
