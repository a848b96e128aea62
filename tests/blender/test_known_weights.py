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
    "face": "issue 15 open: r 0.973, RMSE 0.115: when the jaw opens, the mouth corners are tracked where the lips "
            "meet, above the corners of the lips' outline that the jaw drags down (2.7 of 10.4 px), so the "
            "corners' rise over the jaw's share reads as a smile",
}}


def _users_scene(first_frame, truth):
    """A user's scene: a new file, the film's frames opened as a clip, the fifteen points placed on its
    first frame. Returns (scene, clip)."""
    import bpy

    from facedrive.facedrive_addon.core import points as P

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = 25
    clip = bpy.data.movieclips.load(str(first_frame))
    scene.active_clip = clip
    w, h = clip.size
    for p, (x, y) in zip(P.POINTS, truth[0]):
        track = clip.tracking.tracks.new(name=P.track_name(p), frame=1)
        track.markers.find_frame(1).co = (x / w, 1.0 - y / h)
    return scene, clip


@pytest.fixture(scope="module", params=list(FACES))
def fitted(request, addon, shared_data, tmp_path_factory):
    import bpy

    sys.path.insert(0, str(REPO / "scripts"))
    from film_ict import film, strip

    from facedrive.facedrive_addon import workflow

    out = tmp_path_factory.mktemp("ict_film")
    first_frame, weights, truth, _ = film(out, FRAMES, SIZE, SAMPLES, face=FACES[request.param],
                                          folder=shared_data / "ict_facekit")
    scene, clip = _users_scene(first_frame, truth)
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
    # Issue 19, item 5: the same film driven back through a character's own ARKit keys. ICT's head (the
    # neutral, as a user's character) with its 53 scans as shape keys, Fit Curves and Drive as a user runs
    # them (Drive With: Auto takes the keys), each key's value read per frame as the scene plays it.
    from film_ict import CHANNELS, add_ict_head
    from ict import ICT

    ict = ICT(shared_data / "ict_facekit")
    character, _ = add_ict_head(scene.collection, ict, keys=sorted(ict.expressions), name="Character")
    for kb in character.data.shape_keys.key_blocks[1:]:
        kb.value = 0.0
    bpy.context.view_layer.objects.active = character
    character.select_set(True)
    with bpy.context.temp_override(active_object=character, object=character):
        assert bpy.ops.facedrive.fit_curves() == {"FINISHED"}
        assert bpy.ops.facedrive.drive() == {"FINISHED"}
    assert character.facedrive.keys_driven
    scan_keys = {k: c for c, keys in zip(CURVES, CHANNELS.values()) for k in keys}
    kb = character.data.shape_keys.key_blocks
    values = {k: [] for k in scan_keys}
    for f in range(1, FRAMES + 1):
        scene.frame_set(f)
        for k in scan_keys:
            values[k].append(kb[k].value)
    keys = {}
    for k, curve in scan_keys.items():
        got, want = np.array(values[k]), weights[:, CURVES.index(curve)]
        keys[k] = (float(np.corrcoef(got, want)[0, 1]), float(np.sqrt(np.mean((got - want) ** 2))))
    print("ARKit keys driven from the film:", {k: tuple(round(v, 3) for v in x) for k, x in keys.items()})
    return request.param, dict(zip(CURVES, zip(r, rmse))), note, keys


@pytest.mark.parametrize("curve", CURVES)
def test_calibrated_curves_from_a_rendered_face_are_its_known_weights(fitted, curve, request):
    face, figures, note, _ = fitted
    reason = NOT_MET.get(face, {}).get(curve)
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))
    r, rmse = figures[curve]
    assert r >= R_MIN and rmse <= RMSE_MAX, (face, curve, note)


_SMALL = ("issue 15 open: the motions that tell {what} apart from the smiles and the lips' sideways motion are a "
          "few pixels ({how}), and the tracker's mouth points are off by up to 0.02-0.04 eye distances (90th "
          "percentile) in this film; from the film's true points r {exact}. Tracked: r = {r}, RMSE {rmse}")
EXTRA_NOT_MET = {c: _SMALL.format(what=what, how=how, exact=exact, r=r, rmse=e) for c, what, how, exact, r, e in (
    ("stretch_l", "a stretch", "it moves its corner 0.074 eye distances out and 0.034 down", 0.977, 0.863, 0.056),
    ("stretch_r", "a stretch", "it moves its corner 0.074 eye distances out and 0.034 down", 0.964, -0.031, 0.149),
    ("pucker", "a pucker", "it moves each corner 0.052 eye distances in", 0.932, 0.876, 0.082),
    ("jaw_left", "the jaw's sideways motion", "it moves the lower lip 0.088 eye distances across, the corners 0.05",
     0.946, 0.576, 0.110),
    ("jaw_right", "the jaw's sideways motion", "it moves the lower lip 0.088 eye distances across, the corners 0.05",
     0.888, 0.234, 0.194))}
EXTRA_NOT_MET["mouth_right"] = ("issue 15 open: the lips' sideways motion to the right reads r 0.943, RMSE 0.100 "
                                "through the tracker (0.999 from the film's true points), just above the bound")
"""Extra channels whose figures from the rendered film miss the goal, with the reason."""


@pytest.fixture(scope="module")
def extras_fitted(addon, shared_data, tmp_path_factory):
    """A face sampled from ICT's identities (seed 3; the channels' table is the generic neutral's) performing
    known runs of the twelve extra channels' scans over an opening jaw (scripts/extra_film.py, seed 7), rendered, tracked from its first frame's true points, fitted with the
    scene's defaults: each extra channel against its weight."""
    import bpy

    sys.path.insert(0, str(REPO / "scripts"))
    from extra_film import SCANS, performance
    from film_ict import film, strip

    from facedrive.facedrive_addon import workflow
    from facedrive.facedrive_addon.core.channels import EXTRA_CHANNELS

    W, jaw = performance(FRAMES, 7)
    known = (np.c_[W, jaw], dict(SCANS) | {"jaw": ("jawOpen",)})
    out = tmp_path_factory.mktemp("ict_extra_film")
    first_frame, _, truth, _ = film(out, FRAMES, SIZE, SAMPLES, face=FACES["sampled"], folder=shared_data / "ict_facekit",
                                    known=known)
    scene, clip = _users_scene(first_frame, truth)
    workflow.track_clip(clip, scene)
    res = workflow.curves_from_clip(clip, scene)
    tracked, _, _ = workflow.points_from_clip(clip)
    art = REPO / "out" / "test-artifacts"
    art.mkdir(parents=True, exist_ok=True)
    np.savez(art / "known_weights_extra.npz", truth=truth, tracked=tracked, weights=W, jaw=jaw)
    peaks = {c: int(np.argmax(W[:, EXTRA_CHANNELS.index(c)])) for c in ("pucker", "stretch_l", "jaw_left", "mouth_right")}
    strip(art / "known_weights_extra.png", first_frame, truth, tracked, "extra", {"rest": 0} | peaks)
    from facedrive.facedrive_addon.core.curves import CurveParams, compute_curves

    exact = compute_curves(truth, params=CurveParams(scale="CALIBRATED", neutral=res.neutral))
    figures = {}
    for k, c in enumerate(EXTRA_CHANNELS):
        got, want = res.extra_fitted[:, k], W[:, k]
        figures[c] = (float(np.corrcoef(got, want)[0, 1]), float(np.sqrt(np.mean((got - want) ** 2))),
                      float(np.corrcoef(exact.extra_fitted[:, k], want)[0, 1]))
    print("extra channels, rendered and tracked (r, RMSE; r from the true points):",
          {c: tuple(round(v, 3) for v in f) for c, f in figures.items()})
    return figures


@pytest.mark.parametrize("channel", ["smile_l", "smile_r", "stretch_l", "stretch_r", "pucker", "jaw_left", "jaw_right",
                                     "mouth_left", "mouth_right", "brow_inner", "brow_outer_l", "brow_outer_r"])
def test_extra_channels_from_a_rendered_face_are_its_known_weights(extras_fitted, channel, request):
    """Issue 19's bound for every mapped key (r ≥ 0.9, RMSE ≤ 0.1), on the extra channels: a character's
    mouthPucker … key is its channel times the mapping's gain (1)."""
    reason = EXTRA_NOT_MET.get(channel)
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))
    r, rmse, _ = extras_fitted[channel]
    assert r >= R_MIN and rmse <= RMSE_MAX, (channel, round(r, 3), round(rmse, 3))


KEY_OF = {"jawOpen": "mouth", "eyeBlink_L": "eye_l", "eyeBlink_R": "eye_r", "mouthSmile_L": "face",
          "mouthSmile_R": "face", "browInnerUp_L": "brow", "browInnerUp_R": "brow", "browOuterUp_L": "brow",
          "browOuterUp_R": "brow"}


@pytest.mark.parametrize("key", list(KEY_OF))
def test_a_characters_arkit_keys_driven_from_the_film_are_the_known_weights(fitted, key, request):
    """Issue 19, item 5: the film tracked and driven back through a character's own ARKit shape keys (Fit
    Curves, then Drive with the default mapping): each key's value against the weight that made the film,
    r ≥ 0.9 and RMSE ≤ 0.1. A key misses where its curve does (NOT_MET)."""
    face, _, note, keys = fitted
    reason = NOT_MET.get(face, {}).get(KEY_OF[key])
    if reason:
        request.applymarker(pytest.mark.xfail(strict=True, reason=reason))
    r, rmse = keys[key]
    assert r >= R_MIN and rmse <= RMSE_MAX, (face, key, round(r, 3), round(rmse, 3), note)
