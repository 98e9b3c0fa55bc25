"""Fixtures shared by the physics tests: Kar's vehicle on Kar's dry sand (the paper's case)."""

import pytest

import tracked_env as te


@pytest.fixture(scope="module")
def kar():
    return te.load_vehicle("kar")


@pytest.fixture(scope="module")
def kar_soil():
    return te.load_soil("kar-dry-sand")
