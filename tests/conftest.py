"""Test-wide settings: DDS stays on this machine, plots render off-screen."""

import os
from pathlib import Path

import pytest
from package_tests import package_of
from ros_harness import allocate_domain

from flexlink_common.network import network_env

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
network_env(os.environ)  # this process's own nodes listen on loopback only too
os.environ["MPLBACKEND"] = "Agg"


@pytest.fixture
def domain():
    """A ROS_DOMAIN_ID of this test's own for as long as the test runs."""
    with allocate_domain() as d:
        yield d


def pytest_addoption(parser):
    parser.addini("flexlink_package", "colcon test: run only this package's test files "
                  "(package_tests.package_of)", default="")


def pytest_ignore_collect(collection_path: Path, config):
    package = config.getini("flexlink_package")
    if not package or collection_path.suffix != ".py" or \
            not collection_path.name.startswith("test_"):
        return None
    return package_of(collection_path) != package
