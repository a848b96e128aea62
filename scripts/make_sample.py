"""Make sample_blends/: the sample head filmed while driven by a known laugh (maintainers run this).

    .venv/bin/python scripts/make_sample.py [--frames 250] [--size 360] [--seed 0] [--out DIR]

(`--seed` renders the same performance with another Cycles noise; with `--out DIR`,
`scripts/demo.py --scene DIR/sample_head.blend --out DIR/demo` then measures the loop on it.)

Writes
- sample_blends/sample_clip.mp4   the rendered clip (H.264), the project's own footage;
- sample_blends/sample_truth.csv  the five curves that drove it (the ground truth);
- sample_blends/sample_head.blend the sample head with its landmarks (rig) and the clip loaded, not
  yet tracked or driven: what `make demo` and the tests start from.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "sample_blends"
FRAMES, SIZE, SAMPLES = 250, 360, 16     # the sample's clip: frames, pixels square, Cycles samples


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=FRAMES)
    ap.add_argument("--size", type=int, default=SIZE)
    ap.add_argument("--samples", type=int, default=SAMPLES)
    ap.add_argument("--seed", type=int, default=0, help="Cycles noise seed (one for every frame)")
    ap.add_argument("--out", default=str(OUT))
    args = ap.parse_args(argv)
    sys.path.insert(0, str(REPO / "scripts"))
    from _addon import import_addon

    import_addon()
    for p in build_sample(Path(args.out), args.frames, args.size, args.samples, seed=args.seed):
        print(f"wrote {p} ({p.stat().st_size / 1e6:.1f} MB)")
    return 0


SAMPLE_RIG_VERSION = 1
"""The rig definition the sample head is filmed with (see :func:`build_sample`)."""


def build_sample(out: Path, frames: int = FRAMES, size: int = SIZE, samples: int = SAMPLES,
                 jaw_mode: str = "OPENING", seed: int = 0) -> list[Path]:
    """Render the sample clip and save the sample scene into ``out`` (the add-on must be registered
    and importable as ``facedrive``). Returns the files written.

    The sample head opens its jaw as the video does (jaw mode ``"OPENING"``): the mouth curve measured
    from the clip is then the curve that drove it, and the closed loop compares the two one to one.
    (A new rig's default, ``"AMPLITUDE"`` — SPEC §4 — shapes the opening through the linkage's S-curve,
    which no tracker could undo.)
    """
    import bpy
    import numpy as np
    from mathutils import Vector

    from facedrive.facedrive_addon import fcurves, rig_io, sample, workflow
    from facedrive.facedrive_addon.core import points as P
    from facedrive.facedrive_addon.samples.performance import laugh

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    head = sample.add_sample_head(scene.collection)
    head.facedrive.jaw_mode = jaw_mode
    sample.add_studio(scene, size, size)
    # 16 samples, not 8: the noise is one seed for every frame, so it stays on the screen while the
    # skin moves under it and holds the eye corners' 3.4 px back; at 8 samples the closed loop's l4
    # RMSE over seeds 0, 1, 2 was 0.038, 0.071, 0.053, at 16 0.043, 0.039, 0.048 (twice the time).
    scene.cycles.samples = samples
    # The sample's curves reach 1 by design and its rig is not matched to real faces' magnitudes: the
    # closed loop compares what the tracker reads with the curves that drove the face, on the paper's
    # per-clip scale.
    scene.facedrive.curve_scale = "CLIP_MAX"
    scene.cycles.seed = seed
    scene.render.fps = 25
    n = frames
    scene.frame_start, scene.frame_end = 1, n
    truth = laugh(n)
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "sample_truth.csv", np.column_stack([np.arange(1, n + 1), truth]), delimiter=",",
               fmt=["%d"] + ["%.6f"] * 5, header="frame,fd_mouth,fd_eye_l,fd_eye_r,fd_face,fd_brow", comments="")
    bpy.context.view_layer.objects.active = head
    landmarks = rig_io.landmarks_of(head)
    # The bundled clip was filmed with rig version 1 (placed by hand so that the paper's per-clip face
    # curve reads back the curve that drove it: the eye corners move in its smile); a sample made now
    # keeps it, so that the closed loop measures that sample. Version 2, fitted to real faces, moves the
    # eye corners far less in a smile, which the per-point scale stretches toward noise (the README
    # gives the closed loop's figures with it).
    workflow.setup_rig(head, version=SAMPLE_RIG_VERSION)
    fcurves.write_fit(head, np.arange(1, n + 1), truth, truth)
    workflow.start_driving(head, scene)
    r = scene.render
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = "VIDEO"
    r.image_settings.file_format = "FFMPEG"
    r.ffmpeg.format = "MPEG4"
    r.ffmpeg.codec = "H264"
    # Lossless H.264 (about 4 MB for the 250 frames): at "HIGH" quality (CRF 20) the encoder keeps the
    # blocks whose change is below its threshold as they were, so the sub-pixel first motion of the
    # eye corners never reached the video (their tracks started late; closed-loop l4 RMSE 0.056 →
    # 0.038 lossless, 0.049 at CRF 17).
    r.ffmpeg.constant_rate_factor = "LOSSLESS"
    r.filepath = str(out / "sample_clip_")
    t0 = time.perf_counter()
    bpy.ops.render.render(animation=True)
    print(f"rendered {n} frames in {time.perf_counter() - t0:.0f} s")
    clip_path = out / "sample_clip.mp4"
    sorted(out.glob("sample_clip_*.mp4"))[-1].replace(clip_path)
    # The ready scene: head with landmarks, nothing tracked or driven, the clip loaded (relative path).
    workflow.clear(head)
    rig_io.store_landmarks(head, landmarks, own=False)        # the sample's own: Clear keeps them
    workflow.setup_rig(head, version=SAMPLE_RIG_VERSION)
    clip = bpy.data.movieclips.load(str(clip_path))
    scene.active_clip = clip
    # The fifteen points on the first frame, as a user would place them in the Clip Editor: the
    # head's own landmarks seen through the camera (keyed markers, taken as truth by the tracker).
    from bpy_extras.object_utils import world_to_camera_view

    for p in P.POINTS:
        t = clip.tracking.tracks.new(name=P.track_name(p), frame=1)
        co = world_to_camera_view(scene, scene.camera, head.matrix_world @ Vector(landmarks[p.id]))
        t.markers.find_frame(1).co = (co.x, co.y)
    scene.frame_set(1)
    blend = out / "sample_head.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), compress=True, relative_remap=True)
    clip.filepath = "//" + clip_path.name
    bpy.ops.wm.save_mainfile(compress=True)
    for extra in out.glob("*.blend1"):
        extra.unlink()
    return [clip_path, out / "sample_truth.csv", blend]


if __name__ == "__main__":
    # The bpy 4.2 *module* (which `make sample` uses, so that every Blender from 4.2 on opens the
    # .blend) crashes in its interpreter teardown once the add-on has registered a frame handler;
    # everything is written and reported by now, so leave without the teardown.
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
