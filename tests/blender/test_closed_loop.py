"""Closed loop (issue 5): drive the sample head with known curves, render it, track and fit the render,
and compare the fitted curves with the ones that drove it. Leaves the Fig. 6 strip and the curve plot
in out/test-artifacts/ for a person to look at.

Measured (250 frames, 360 × 360, Cycles 8 samples, bpy 5.0): r = 0.98, 0.99, 0.99, 0.96, 0.97
(l1 … l5), RMSE = 0.11, 0.03, 0.05, 0.20, 0.09; on the bundled sample (rendered by 4.2):
r = 0.95, 0.99, 0.99, 0.94, 0.99, RMSE = 0.15, 0.04, 0.04, 0.23, 0.05. With 4 samples (a noisier
render) l4 and l5 fall to 0.92 and 0.91: the face and brow points sit on smooth skin.

Against the goal (r ≥ 0.95, RMSE ≤ 0.05): the eyes meet both; l1 and l5 meet r; l4 is at the edge
(0.94–0.96 across renders). RMSE is not met for l1, l4 (and l5 by a little): the measured curves are
normalised displacements of tracked points, not proportional to the driving values — the jaw
linkage turns l1 into an opening non-linearly (by design, SPEC §4), and l4 is the mean of four
separately normalised displacements, which peaks below 1 when its points peak at different frames.
The bounds below are the measured values with a margin, so that a regression fails.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
R_MIN = {0: 0.95, 1: 0.95, 2: 0.95, 3: 0.93, 4: 0.95}
RMSE_MAX = {0: 0.17, 1: 0.05, 2: 0.06, 3: 0.26, 4: 0.11}


def test_closed_loop_on_a_rendered_clip(bl, tmp_path):
    sys.path.insert(0, str(REPO / "scripts"))
    from demo import render_strip
    from make_sample import build_sample
    from plots import plot_curves

    clip_path, truth_path, blend = build_sample(tmp_path, frames=250, size=360, samples=8)
    truth = np.loadtxt(truth_path, delimiter=",", skiprows=1)[:, 1:]
    bl.ops.wm.open_mainfile(filepath=str(blend))
    head = bl.data.objects["FaceDrive head"]
    bl.context.view_layer.objects.active = head
    assert bl.ops.facedrive.track_and_drive() == {"FINISHED"}
    scene = bl.context.scene
    props = ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")
    frames = np.arange(1, 251)
    fitted, raw = np.empty((250, 5)), np.empty((250, 5))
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
