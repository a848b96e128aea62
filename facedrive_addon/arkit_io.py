"""The capture as ARKit weights in a Live Link Face CSV (:mod:`.core.arkit`), from a face object's curves.

The five curves are sampled as the scene plays them (the fit in its NLA track with the animator's keys
on top), mapped to ARKit's shapes by :data:`.core.arkit.DEFAULT_MAPPING`, and written with the head's
yaw, pitch and roll from the clip the curves came from (its point tracks, relative to the fit's neutral
frame, as Head Motion measures them). Nothing in the file is changed.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np

from . import baking, clip_io, fcurves
from .core import arkit
from .core.curves import bridge_gaps
from .core.pose import head_pose, smooth_pose
from .errors import FaceDriveError


def head_angles_for(obj, scene, frames) -> tuple[np.ndarray, str]:
    """Yaw, pitch and roll (F, 3) radians for the scene ``frames``, from the point tracks of the clip the
    object's curves came from, and what to tell the user; zeros (and why) where there is no such clip
    or track. Frames before or after the tracked ones hold the first or last pose."""
    import bpy

    from .workflow import StepError, points_from_clip

    name = obj.facedrive.clip_name
    clip = bpy.data.movieclips.get(name) if name else None
    zeros = np.zeros((len(frames), 3))
    if clip is None:
        return zeros, (f"no head angles: the clip '{name}' is not in the file" if name
                       else "no head angles: the curves name no clip")
    try:
        pts, present, scene_frames = points_from_clip(clip)
    except StepError as exc:
        return zeros, f"no head angles: {exc}"
    scene_frames = np.asarray(scene_frames, dtype=np.float64)
    neutral = int(np.argmin(np.abs(scene_frames - obj.facedrive.neutral_frame)))
    bridged, _ = bridge_gaps(pts, present)
    focal, centre = clip_io.clip_camera(clip)
    try:
        pose = smooth_pose(head_pose(bridged, neutral, centre=centre, focal_px=focal),
                           np.arange(len(bridged), dtype=np.float64))
    except ValueError as exc:
        return zeros, f"no head angles: {exc}"
    ypr = arkit.head_angles(pose.rotvec)
    out = np.column_stack([np.interp(frames, scene_frames, ypr[:, k]) for k in range(3)])
    return out, f"head angles from the tracks of '{clip.name}', relative to frame {obj.facedrive.neutral_frame}"


def export_live_link(obj, scene, path: str) -> str:
    """Write the capture of ``obj`` over the scene's frame range as a Live Link Face CSV at ``path`` (the
    file appears whole or not at all). Returns the report.

    Raises
    ------
    FaceDriveError
        No curves on the object, an empty frame range, or a file that cannot be written.
    """
    if fcurves.fit_action(obj) is None:
        raise FaceDriveError(f"'{obj.name}' has no FaceDrive curves to export: Track & Drive or Fit Curves first")
    if scene.frame_end < scene.frame_start:
        raise FaceDriveError(f"the scene's frame range {scene.frame_start}…{scene.frame_end} is empty")
    if not path:
        raise FaceDriveError("no file to write: choose a .csv file")
    frames = np.arange(scene.frame_start, scene.frame_end + 1)
    fps = scene.render.fps / scene.render.fps_base
    curves, _ = baking.sample_curves(obj, scene, frames)
    if not np.all(np.isfinite(curves)):
        raise FaceDriveError(f"the curves of '{obj.name}' are not finite on some frames (a key set to NaN?): "
                             "nothing was written")
    weights = arkit.weights(curves)
    head, note = head_angles_for(obj, scene, frames)
    text = arkit.write_live_link_csv((frames - frames[0]) / fps, fps, weights, head)
    folder = os.path.dirname(os.path.abspath(path))
    tmp = None
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(suffix=".csv", dir=folder)
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise FaceDriveError(f"'{path}' cannot be written: {exc.strerror or exc}") from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.remove(tmp)
    used = sorted({n for targets in arkit.DEFAULT_MAPPING.values() for n, _ in targets})
    return (f"wrote {len(frames)} frames of '{obj.name}' to {os.path.basename(path)} (ARKit weights: "
            f"{', '.join(used)}; the other {len(arkit.ARKIT_NAMES) - len(used)} at 0; {note})")
