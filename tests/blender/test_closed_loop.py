"""Closed loop (issue 5): drive the sample head with known curves, render it, track and fit the render,
and compare the fitted curves with the ones that drove it. Leaves the Fig. 6 strip and the curve plot
in out/test-artifacts/ for a person to look at (the plot carries the measured r and RMSE).

The render is the bundled sample's (250 frames, 360 × 360, Cycles 16 samples, lossless H.264; the
sample head's jaw in the "OPENING" mode). What limits the loop is the tracker on the eye corners'
small motion in the smile (l4) under the render's fixed noise; what brought it to the goal (the
sample's freckled skin, the lateral orbicularis oculi as a sheet, the cheek going along with the
mouth corner, small studio lights, a lossless video, 16 samples) is in the history of
scripts/make_sample.py and facedrive_addon/samples/head.py.

The RMSE bounds are the goal (0.05); the correlation bounds are stricter than the goal (0.95), near
what is met, so that a regression fails.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
R_MIN = {0: 0.99, 1: 0.98, 2: 0.98, 3: 0.99, 4: 0.99}
RMSE_MAX = {0: 0.05, 1: 0.05, 2: 0.05, 3: 0.05, 4: 0.05}


def test_closed_loop_on_a_rendered_clip(bl, tmp_path):
    sys.path.insert(0, str(REPO / "scripts"))
    from demo import render_strip
    from make_sample import build_sample
    from plots import plot_curves

    clip_path, truth_path, blend = build_sample(tmp_path)      # the bundled sample's settings
    truth = np.loadtxt(truth_path, delimiter=",", skiprows=1)[:, 1:]
    bl.ops.wm.open_mainfile(filepath=str(blend))
    head = bl.data.objects["FaceDrive head"]
    bl.context.view_layer.objects.active = head
    assert bl.ops.facedrive.track_and_drive() == {"FINISHED"}
    scene = bl.context.scene
    props = ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")
    frames = np.arange(1, len(truth) + 1)
    fitted, raw = np.empty((len(frames), 5)), np.empty((len(frames), 5))
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        fitted[i] = [head[p] for p in props]
        raw[i] = [head[p + "_raw"] for p in props]
    r = [np.corrcoef(fitted[:, k], truth[:, k])[0, 1] for k in range(5)]
    rmse = np.sqrt(np.mean((fitted - truth) ** 2, axis=0))
    art = REPO / "out" / "test-artifacts"
    art.mkdir(parents=True, exist_ok=True)
    note = "r = " + ", ".join(f"{x:.3f}" for x in r) + ";  RMSE = " + ", ".join(f"{x:.3f}" for x in rmse)
    plot_curves(art / "closed_loop_curves.png", frames, raw, fitted, truth, title="closed loop", note=note)
    render_strip(bl, scene, clip_path, [1, 70, 88, 130, 190, 230], art / "closed_loop_fig6.png", size=180)
    print(note)
    for k in range(5):
        assert r[k] >= R_MIN[k], (k, note)
        assert rmse[k] <= RMSE_MAX[k], (k, note)
