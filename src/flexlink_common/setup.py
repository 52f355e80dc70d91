"""ament_python package flexlink_common."""

from setuptools import find_packages, setup

package_name = "flexlink_common"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/dds", ["dds/loopback.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="flexlink developers",
    maintainer_email="dev@flexlink.invalid",
    description="The flexlink topic contract (names, layouts, QoS) and node entry helper.",
    license="Apache-2.0",
    entry_points={"console_scripts": []},
)
