"""Fixtures of the install tests: the built linux-x64 extension zip."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def linux_zip():
    """Build the linux-x64 zip (wheels cached in build/wheels)."""
    subprocess.run([sys.executable, str(REPO / "scripts" / "build_extension.py"), "--platforms", "linux-x64"],
                   check=True, cwd=REPO)
    zips = sorted((REPO / "build" / "dist").glob("facedrive-*-linux_x64.zip"))
    assert zips
    return zips[-1]


