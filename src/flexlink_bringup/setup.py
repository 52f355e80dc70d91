"""ament_python package flexlink_bringup."""

from glob import glob

from setuptools import find_packages, setup

package_name = "flexlink_bringup"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="flexlink developers",
    maintainer_email="dev@flexlink.invalid",
    description="Starts the flexlink graph: a launch file and the run_graph runner.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "run_graph = flexlink_bringup.run_graph:main",
            "composed = flexlink_bringup.composed:main",
            "loop = flexlink_bringup.loop:main",
        ],
    },
)
