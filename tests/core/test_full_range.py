"""The calibrated scale's full-range values are what the expression scans say."""
import sys
from pathlib import Path

import pytest

from facedrive_addon.core.curves import FACE_DEPTH, FULL_RANGE, JAW_CORNERS, SCAN_EYE_OPEN, SMILE_CORNERS

pytestmark = pytest.mark.shared_data
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))


def test_full_range_is_the_scans(shared_data):
    from derive_full_range import face_depth, full_range, jaw_corners, scan_eye_open, smile_corners

    assert full_range(shared_data / "ict_facekit") == FULL_RANGE
    assert jaw_corners(shared_data / "ict_facekit") == JAW_CORNERS
    assert smile_corners(shared_data / "ict_facekit") == SMILE_CORNERS
    assert scan_eye_open(shared_data / "ict_facekit") == SCAN_EYE_OPEN
    assert face_depth(shared_data / "ict_facekit") == FACE_DEPTH
