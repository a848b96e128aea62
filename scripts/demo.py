"""The main job on the bundled sample (``make demo``): clip → tracked points → five curves → driven face.

Opens sample_blends/sample_head.blend (the sample head with its rig and the sample clip, the fifteen
points placed on its first frame), runs Track & Drive as the N-panel button does, and writes to the
output folder:

- ``driven.blend``   the driven scene (open it in Blender and press play);
- ``fig6.png``       video frames above, the driven face below (the paper's Fig. 6);
- ``curves.png``     raw samples beside the fitted curves and the known curves of the sample;
- ``curves.csv``, ``coefficients.csv``   the same as numbers, and the 16 × 5 coefficient table.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from _addon import import_addon  # noqa: E402
from plots import plot_curves, write_curves_csv  # noqa: E402


def render_strip(bpy, scene, clip_path, frames, out_png, size=240):
    """Video frames (from the clip) above, the driven face rendered from the same camera below."""
    import cv2
    import numpy as np

    cap = cv2.VideoCapture(str(clip_path))
    top, bottom = [], []
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.cycles.samples = 8
    tmp = Path(out_png).with_suffix(".frame.png")
    if hasattr(scene.render.image_settings, "media_type"):       # 5.0: pick still images first
        scene.render.image_settings.media_type = "IMAGE"
    scene.render.image_settings.file_format = "PNG"
    for f in frames:
        cap.set(cv2.CAP_PROP_POS_FRAMES, f - 1)
        ok, img = cap.read()
        top.append(cv2.resize(img, (size, size)) if ok else np.zeros((size, size, 3), np.uint8))
        scene.frame_set(f)
        scene.render.filepath = str(tmp)
        bpy.ops.render.render(write_still=True)
        bottom.append(cv2.imread(str(tmp)))
    cap.release()
    tmp.unlink(missing_ok=True)
    strip = np.vstack([np.hstack(top), np.hstack(bottom)])
    for i, f in enumerate(frames):
        cv2.putText(strip, f"frame {f}", (i * size + 6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
    cv2.putText(strip, "video", (6, size - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
    cv2.putText(strip, "driven face", (6, 2 * size - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1)
    cv2.imwrite(str(out_png), strip)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/demo", help="output folder")
    ap.add_argument("--scene", default=str(REPO / "sample_blends" / "sample_head.blend"))
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    import_addon()
    import bpy
    import numpy as np

    from facedrive.facedrive_addon import clip_io, fcurves
    from facedrive.facedrive_addon.core.curves import CURVE_PROPS

    t0 = time.perf_counter()
    bpy.ops.wm.open_mainfile(filepath=args.scene)
    scene = bpy.context.scene
    head = bpy.data.objects["FaceDrive head"]
    bpy.context.view_layer.objects.active = head
    clip = scene.active_clip
    print(f"scene: {args.scene}\n  clip '{clip.name}': {clip.frame_duration} frames {clip.size[0]}×{clip.size[1]}, "
          f"face '{head.name}': {len(head.data.vertices)} vertices")
    t1 = time.perf_counter()
    result = bpy.ops.facedrive.track_and_drive()
    print(f"Track & Drive: {result.pop()} in {time.perf_counter() - t1:.1f} s\n  {head.facedrive.status}")
    bpy.ops.wm.save_as_mainfile(filepath=str(out / "driven.blend"), copy=True, relative_remap=False)

    frames = np.arange(scene.frame_start, scene.frame_end + 1)
    fitted = np.empty((len(frames), 5))
    raw = np.empty((len(frames), 5))
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        fitted[i] = [head[p] for p in CURVE_PROPS]
        raw[i] = [head[p + fcurves.RAW_SUFFIX] for p in CURVE_PROPS]
    truth_file = Path(args.scene).resolve().with_name("sample_truth.csv")     # the curves that drove it
    truth = np.loadtxt(truth_file, delimiter=",", skiprows=1)[:, 1:] if truth_file.exists() else None
    if truth is not None and len(truth) != len(frames):
        truth = None
    write_curves_csv(out / "curves.csv", frames, raw, fitted, truth)
    coef = np.asarray(head["fd_coefficients"]).reshape(-1, 5)
    np.savetxt(out / "coefficients.csv", coef, delimiter=",", fmt="%.9g",
               header="fit coefficients (rows: degree 0..15 or per window); columns: mouth,eye_l,eye_r,face,brow")
    note = ""
    if truth is not None:
        r = [np.corrcoef(fitted[:, k], truth[:, k])[0, 1] for k in range(5)]
        rmse = np.sqrt(np.mean((fitted - truth) ** 2, axis=0))
        note = ("against the known curves:  r = " + ", ".join(f"{x:.3f}" for x in r) +
                ";  RMSE = " + ", ".join(f"{x:.3f}" for x in rmse))
        print("  " + note)
    plot_curves(out / "curves.png", frames, raw, fitted, truth,
                title="FaceDrive: the five curves tracked from the sample clip", note=note)
    peaks = sorted({int(frames[np.argmax(fitted[:, k])]) for k in (0, 3, 4)} | {int(frames[0]), int(frames[len(frames) // 3])})
    render_strip(bpy, scene, clip_io.clip_file(clip), peaks[:6], out / "fig6.png")
    for name in ("driven.blend", "fig6.png", "curves.png", "curves.csv", "coefficients.csv"):
        print(f"wrote {out / name}")
    print(f"done in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
