"""Shared fixtures: the Rust reference values (tests/reference.json)."""

import json
from pathlib import Path

import numpy as np
import pytest

REFERENCE = Path(__file__).with_name("reference.json")


@pytest.fixture(scope="session")
def ref():
    """hirl-core's values for seeded inputs, written by python/reference/tests/fixture.rs."""
    with REFERENCE.open() as f:
        return json.load(f)

