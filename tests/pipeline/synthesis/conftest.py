"""Shared fixtures of the synthesis tests."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # synth_helpers

from synth_helpers import FIXTURES  # noqa: E402


@pytest.fixture
def fixtures() -> Path:
    return FIXTURES
