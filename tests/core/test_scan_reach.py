"""The tracker's edge-search reach (and the upper lip's room across the mouth) is what the expression scans say (not a number tuned on footage)."""
import sys
from pathlib import Path

import pytest

from facedrive_addon.core.tracking import SCAN_ACROSS, SCAN_REACH

pytestmark = pytest.mark.shared_data
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))


def test_scan_reach_is_the_scans(shared_data):
    from derive_scan_reach import scan_reach

    assert scan_reach(shared_data / "ict_facekit") == SCAN_REACH


def test_scan_across_is_the_scans(shared_data):
    from derive_scan_reach import scan_across

    assert scan_across(shared_data / "ict_facekit") == SCAN_ACROSS
