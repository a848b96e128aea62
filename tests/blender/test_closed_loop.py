"""Closed loop (issue 5): drive the sample head with known curves, render it, track and fit the render,
and compare the fitted curves with the ones that drove it. Leaves the Fig. 6 strip and the curve plot
in out/test-artifacts/ for a person to look at.

Measured (250 frames, 360 × 360, Cycles 16 samples, lossless H.264, bpy 5.0; the sample head's jaw
in the "OPENING" mode, where lips and jaw part the mouth by l1 × the widest opening):
r = 1.000, 0.996, 0.992, 0.998, 1.000 (l1 … l5), RMSE = 0.010, 0.031, 0.049, 0.042, 0.009 — the
goal (r ≥ 0.95, RMSE ≤ 0.05) is met for all five. The same performance with other noise
(`scripts/make_sample.py --seed N --out DIR`, then `scripts/demo.py --scene DIR/sample_head.blend`):
seed 1 RMSE 0.010, 0.027, 0.038, 0.039, 0.010; seed 2 0.009, 0.023, 0.037, 0.047, 0.009. With the
driven landmark vertices projected exactly through the sample's camera (no tracker) the curves come
back with RMSE 0.006, 0.009, 0.009, 0.010, 0.001: what remains is the tracker's.

What is left is mostly l4's eye-corner terms d'_9, d'_10: each is normalised by its own maximum,
and the eye corners move 3.4 px in the smile; the tracked ones follow 0.5–0.8 of it, a little late
on the rise. The render's noise is one seed for every frame, so it stays put on the screen while the
skin moves under it and holds the patches back where the motion is that small.
What brought the loop here, on the sample's side: freckles on the skin (the texture a tracker
follows on real skin; a smooth head leaves the patches around the mouth and eye corners reading "no
motion"); the lateral orbicularis oculi as a sheet, which moves the eye corner and the skin around it
alike (the earlier small sphincter moved the corner 1.8 px and left its surroundings still: l1 RMSE
was 0.055 and l4 0.185); the zygomatic major and risorius taking the cheek beside the mouth corner
along (l4 0.080 → 0.070); small studio lights, whose soft shadows leave less of that fixed noise
(4.0 → 2.9 grey levels; l4 → 0.056); a lossless video: at CRF 20 the encoder left blocks whose
change was below its threshold as they were, so the eye corners' first sub-pixel motion never reached
the video (l4 → 0.038; 0.049 at CRF 17; PNG frames 0.040); and 16 samples instead of 8: at 8 the
result hung on the noise (l4 over seeds 0, 1, 2: 0.038, 0.071, 0.053).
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
