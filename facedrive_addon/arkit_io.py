"""ARKit captures in and out as Live Link Face CSVs (:mod:`.core.arkit`).

Export: the five curves (or, on request, the extra channels) are sampled as the scene plays them (the fit
in its NLA track with the animator's keys on top), mapped to ARKit's shapes by
:data:`.core.arkit.DEFAULT_MAPPING` (:data:`.core.arkit.EXTRA_MAPPING`), and written
with the head's yaw, pitch and roll from the clip the curves came from (its point tracks, relative to
the fit's neutral frame, as Head Motion measures them). Nothing in the file is changed.

Import: a CSV's weights key the mesh's shape keys whose names spell ARKit shapes (:func:`.core.arkit.
canonical`), as plain F-curves in an action of the shape-key block ("FaceDrive ARKit: <object>"), one
key per scene frame the capture reaches from the scene's start; Clear removes that action and puts the
keys' values back.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np

from . import baking, fcurves, head_motion, owned
from .core import arkit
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
    try:
        pose = head_motion.measure_pose(pts, present, neutral, clip)
    except ValueError as exc:
        return zeros, f"no head angles: {exc}"
    ypr = arkit.head_angles(pose.rotvec)
    out = np.column_stack([np.interp(frames, scene_frames, ypr[:, k]) for k in range(3)])
    return out, f"head angles from the tracks of '{clip.name}', relative to frame {obj.facedrive.neutral_frame}"


def export_live_link(obj, scene, path: str, extra_channels: bool = False) -> str:
    """Write the capture of ``obj`` over the scene's frame range as a Live Link Face CSV at ``path`` (the
    file appears whole or not at all), the five curves on their shapes (:data:`.core.arkit.DEFAULT_MAPPING`)
    or, with ``extra_channels``, :data:`.core.arkit.EXTRA_MAPPING`. Returns the report.

    Raises
    ------
    FaceDriveError
        No curves on the object (or no extra channels, where asked for), an empty frame range, or a file
        that cannot be written.
    """
    if fcurves.fit_action(obj) is None:
        raise FaceDriveError(f"'{obj.name}' has no FaceDrive curves to export: Track & Drive or Fit Curves first")
    if scene.frame_end < scene.frame_start:
        raise FaceDriveError(f"the scene's frame range {scene.frame_start}…{scene.frame_end} is empty")
    if not path:
        raise FaceDriveError("no file to write: choose a .csv file")
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise FaceDriveError(f"'{folder}' is a file, not a folder: choose where the CSV goes")
    frames = np.arange(scene.frame_start, scene.frame_end + 1)
    fps = scene.render.fps / scene.render.fps_base
    if extra_channels and not fcurves.has_extras(obj):
        raise FaceDriveError(f"the fit of '{obj.name}' has no extra channels (it was made before them): Fit Curves "
                             "again, or export without Extra Channels")
    mapping = arkit.EXTRA_MAPPING if extra_channels else arkit.DEFAULT_MAPPING
    curves, _ = baking.sample_curves(obj, scene, frames, extras=extra_channels)
    if not np.all(np.isfinite(curves)):
        raise FaceDriveError(f"the curves of '{obj.name}' are not finite on some frames (a key set to NaN?): "
                             "nothing was written")
    weights = arkit.weights(curves, mapping)
    head, note = head_angles_for(obj, scene, frames)
    text = arkit.write_live_link_csv((frames - frames[0]) / fps, fps, weights, head)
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
    used = sorted({n for targets in mapping.values() for n, _ in targets})
    return (f"wrote {len(frames)} frames of '{obj.name}' to {os.path.basename(path)} (ARKit weights: "
            f"{', '.join(used)}; the other {len(arkit.ARKIT_NAMES) - len(used)} at 0; {note})")


ARKIT_ACTION = "FaceDrive ARKit"


def remove_import(obj) -> None:
    """Remove an imported capture's action from the shape keys and put their values back."""
    import json

    import bpy

    act = obj.facedrive.arkit_action
    keys = obj.data.shape_keys if obj.type == "MESH" else None
    if keys is not None and act is not None and keys.animation_data is not None and keys.animation_data.action == act:
        keys.animation_data.action = None
        owned.release_key_anim_data(obj)
    if keys is not None and obj.facedrive.arkit_rest:
        for name, value in json.loads(obj.facedrive.arkit_rest).items():
            kb = keys.key_blocks.get(name)
            if kb is not None:
                kb.value = value
    obj.facedrive.arkit_action = None
    obj.facedrive.arkit_rest = ""
    if act is not None and act.users == 0:
        bpy.data.actions.remove(act)


def import_live_link(obj, scene, text: str, source: str = "the CSV") -> str:
    """Key the object's ARKit-named shape keys from a Live Link Face CSV's text, one key per scene frame
    from the scene's start (a capture at another rate is resampled to the scene's by time). Returns the
    report. A capture imported before is replaced.

    Raises
    ------
    FaceDriveError
        Not a usable CSV, no ARKit-named shape keys, or shape keys animated by an action that is not an
        imported capture (the user's, or FaceDrive's bake).
    """
    import json

    try:
        cap = arkit.read_live_link_csv(text)
        seconds, rate = arkit.timecode_seconds(cap.timecodes)
    except ValueError as exc:
        raise FaceDriveError(f"{source} cannot be read as a Live Link Face CSV: {exc}") from None
    if len(seconds) == 0:
        raise FaceDriveError(f"{source} has no rows")
    if np.any(np.diff(seconds) <= 0):
        raise FaceDriveError(f"{source}'s timecodes do not rise row by row (at {rate} fps)")
    from .keydrive import arkit_keys

    targets = arkit_keys(obj, ours_too=True)
    if not targets:
        raise FaceDriveError(f"'{obj.name}' has no shape keys named after ARKit's shapes (jawOpen, eyeBlinkLeft, "
                             "eyeBlink_L, …): nothing to key")
    if obj.facedrive.keys_driven:
        raise FaceDriveError(f"the shape keys of '{obj.name}' are driven by its FaceDrive curves, which would hide "
                             "the capture: Clear FaceDrive first (or import onto another copy)")
    keys = obj.data.shape_keys
    ad = keys.animation_data
    ours = obj.facedrive.arkit_action
    if ad is not None and ad.action is not None and ad.action != ours:
        who = ("FaceDrive's bake (Clear FaceDrive first)" if ad.action == obj.facedrive.bake_action
               else f"the action '{ad.action.name}' (unassign it in the Dope Sheet's Shape Key Editor first)")
        raise FaceDriveError(f"the shape keys of '{obj.name}' are already animated by {who}")
    fps = scene.render.fps / scene.render.fps_base
    frames, rows = arkit.rows_on_frames(seconds, fps, scene.frame_start)
    column = {n: i for i, n in enumerate(arkit.ARKIT_NAMES)}
    rest = json.loads(obj.facedrive.arkit_rest) if obj.facedrive.arkit_rest else \
        {k: keys.key_blocks[k].value for k in targets}
    remove_import(obj)
    act = fcurves.key_values_action(obj, f"{ARKIT_ACTION}: {obj.name}", frames,
                                    {name: cap.weights[rows, column[shape]] for name, shape in targets.items()})
    obj.facedrive.arkit_action = act
    obj.facedrive.arkit_rest = json.dumps({k: rest.get(k, keys.key_blocks[k].value) for k in targets})
    unused = sorted({n for n in arkit.ARKIT_NAMES if cap.weights[:, column[n]].any()} - set(targets.values()))
    msg = (f"keyed {len(targets)} shape keys of '{obj.name}' from {source} ({len(cap.timecodes)} rows at {rate} fps "
           f"on frames {frames[0]}…{frames[-1]} at the scene's {fps:g} fps)")
    if unused:
        msg += f"; the capture also moves {len(unused)} shape(s) this mesh has no key for ({', '.join(unused[:6])}"
        msg += ", …)" if len(unused) > 6 else ")"
    return msg
