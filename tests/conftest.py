"""Test-wide settings: DDS stays on this machine, plots render off-screen."""

import os

import pytest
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
