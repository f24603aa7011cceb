"""Shared fixtures: the parameter set and the compiled host libraries."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"


def build_target(target: str) -> Path:
    """Build a make target (a file under build/) if it is missing or stale."""
    subprocess.run(["make", "-s", "-C", str(ROOT), target], check=True)
    return ROOT / target


@pytest.fixture(scope="session")
def wip_params():
    from verify import wip_reference
    return wip_reference.load_params()
