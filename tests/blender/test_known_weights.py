"""A rendered real face driven by known scan weights (issue 18): ICT-FaceKit's neutral face, and a face
sampled from its identity shapes that nobody scanned (seed 3: its eyes 9% closer together, its mouth
0.9 cm nearer the eyes; not the face the calibrated scale comes from) perform jaw openings, blinks, a
wink, a smile and raised brows with the light-stage expression scans as shape keys
(``scripts/film_ict.py``), are rendered, opened as a clip with the fifteen points placed on its first
frame, tracked, and fitted with the scene's defaults (calibrated scale, neutral frame picked). Each
calibrated curve against the weight that made it. Leaves a strip of frames with the true and the tracked
points in out/test-artifacts/ for a person to look at.

Bounds at the issue's goal: r ≥ 0.9 and RMSE ≤ 0.1 per channel. From the same face's true points the
curves meet the goal (tests/core/test_calibrated_scale.py): what is left is the tracker's.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
FRAMES, SIZE, SAMPLES = 150, 240, 16
FACES = {"neutral": None, "sampled": 3}
R_MIN, RMSE_MAX = 0.9, 0.1
CURVES = ("mouth", "eye_l", "eye_r", "face", "brow")
NOT_MET = {"neutral": {
    "face": "issue 15 open: when the jaw opens, the mouth corners are tracked where the lips meet, above the "
            "corners of the lips' outline that the jaw drags down (2.7 of 10.4 px), so the corners' rise over "
            "the jaw's share reads as a smile",
}}


@pytest.fixture(scope="module", params=list(FACES))
def fitted(request, addon, shared_data, tmp_path_factory):
    import bpy

    sys.path.insert(0, str(REPO / "scripts"))
    from film_ict import film, strip

    from facedrive.facedrive_addon import workflow
    from facedrive.facedrive_addon.core import points as P

    out = tmp_path_factory.mktemp("ict_film")
    first_frame, weights, truth, _ = film(out, FRAMES, SIZE, SAMPLES, face=FACES[request.param],
                                          folder=shared_data / "ict_facekit")
    # A user's scene: the frames opened as a clip, the fifteen points placed on its first frame.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = 25
    clip = bpy.data.movieclips.load(str(first_frame))
    scene.active_clip = clip
    w, h = clip.size
    for p, (x, y) in zip(P.POINTS, truth[0]):
        track = clip.tracking.tracks.new(name=P.track_name(p), frame=1)
        track.markers.find_frame(1).co = (x / w, 1.0 - y / h)
    print(workflow.track_clip(clip, scene))
    res = workflow.curves_from_clip(clip, scene)
    tracked, _, _ = workflow.points_from_clip(clip)
    art = REPO / "out" / "test-artifacts"
    art.mkdir(parents=True, exist_ok=True)
    strip(art / f"known_weights_{request.param}.png", first_frame, truth, tracked, request.param)
    assert len(res.fitted) == FRAMES
    r = [np.corrcoef(res.fitted[:, k], weights[:, k])[0, 1] for k in range(5)]
    rmse = np.sqrt(np.mean((res.fitted - weights) ** 2, axis=0))
    note = ("r = " + ", ".join(f"{x:.3f}" for x in r) + ";  RMSE = " + ", ".join(f"{x:.3f}" for x in rmse)
            + f"  ({res.neutral_note})")
    print(note)
    return request.param, dict(zip(CURVES, zip(r, rmse))), note


@pytest.mark.parametrize("curve", CURVES)
def test_calibrated_curves_from_a_rendered_face_are_its_known_weights(fitted, curve, request):
    face, figures, note = fitted
    reason = NOT_MET.get(face, {}).get(curve)
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))
    r, rmse = figures[curve]
    assert r >= R_MIN and rmse <= RMSE_MAX, (face, curve, note)
