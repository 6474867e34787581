"""Fixtures of the benchmark-harness tests: the C++ runner, built once."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.omplapp_data import runner_binary


@pytest.fixture(scope="session")
def runner() -> Path:
    """The C++ runner (built if needed); the test skips when it cannot be built."""
    return runner_binary()
