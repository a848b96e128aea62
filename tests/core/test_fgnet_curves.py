"""The five curves from the real FGNet annotations (1000 frames of a talking, laughing face)."""
import numpy as np
import pytest

from facedrive_addon.core.curves import compute_curves
from tests.fixtures.fgnet import fgnet_to_points

pytestmark = pytest.mark.shared_data


def test_curves_from_real_annotations(fgnet):
    _, lm = fgnet
    pts = fgnet_to_points(lm)
    res = compute_curves(pts)
    assert res.fitted.shape == (1000, 5)
    assert not np.isnan(res.fitted).any()
    assert res.fitted.min() >= 0.0 and res.fitted.max() <= 1.0
    assert res.fit.mode == "WINDOWED"                       # 40 s: the long-clip mode, and it says why
    assert "1000 frames" in res.fit.reason
    r = np.corrcoef(res.fitted[:, 0], res.raw[:, 0])[0, 1]
    assert r >= 0.9, f"mouth curve l1 vs raw B'_1: r = {r:.3f}"
    # Every curve carries signal: something moves in a talking, laughing face.
    assert np.all(res.fitted.max(axis=0) > 0.5)


def test_paper_polynomial_on_the_papers_length(fgnet):
    """The paper's own setting: 156 frames (6.24 s), one degree-15 polynomial per curve."""
    _, lm = fgnet
    res = compute_curves(fgnet_to_points(lm)[:156])
    assert res.fit.mode == "POLYNOMIAL" and res.fit.coefficients.shape == (16, 5)
    r = np.corrcoef(res.fitted[:, 0], res.raw[:, 0])[0, 1]
    assert r >= 0.9
