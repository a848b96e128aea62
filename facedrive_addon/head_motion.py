"""The head's own motion on the face object (the scene's *Head Motion* setting).

The pose of every frame (:mod:`.core.pose`, relative to the neutral frame, which is taken as seen from
the front) turns the object about its nose tip and moves it with the nose tip, from the transform the
object had when the motion was first written. That transform is kept (``facedrive.pose_rest``): a
second Track & Drive starts from it again instead of from a frame of the first one's motion, and Clear
(or a fit written without Head Motion) puts it back. The curves are location and rotation F-curves in
the fit's action, so they sit in the same NLA strip as the five curves.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import clip_io
from .core.curves import bridge_gaps
from .core.landmarks import face_frame
from .core.pose import head_pose, pose_in_object, smooth_pose
from .errors import FaceDriveError


@dataclass
class HeadMotion:
    """The object's matrix_basis per frame (nothing written yet) and what the report says about it."""

    transforms: np.ndarray          # (F, 4, 4)
    rest: np.ndarray                # (4, 4) the object's own transform under the motion
    note: str


def own_transform(obj) -> np.ndarray:
    """The object's own transform: the one kept under written head motion, else its current one."""
    s = obj.facedrive
    if s.has_pose:
        return np.array(s.pose_rest, dtype=np.float64).reshape(4, 4)
    return np.array(obj.matrix_basis, dtype=np.float64)


def plan(obj, points, valid, neutral: int, clip, landmarks) -> HeadMotion:
    """The head motion of tracked points (F, 15, 2) for the object with these landmarks (object space)."""
    bridged, _ = bridge_gaps(points, valid)
    _, h = clip_io.clip_size(clip)
    cam = clip.tracking.camera
    focal = float(cam.focal_length_pixels)
    pp = cam.principal_point_pixels                       # from the bottom-left; the points' y runs down
    try:
        pose = head_pose(bridged, neutral, centre=(pp[0], h - pp[1]), focal_px=focal if focal > 0 else None)
        pose = smooth_pose(pose, np.arange(len(bridged), dtype=np.float64))
        frame = face_frame(landmarks)
    except ValueError as exc:
        raise FaceDriveError(f"the head's motion cannot be measured: {exc}") from None
    R, t = pose_in_object(pose, frame.axes, frame.unit)
    nose = np.asarray(landmarks["N"], dtype=np.float64)
    rest = own_transform(obj)
    about = np.repeat(np.eye(4)[None], len(R), axis=0)
    about[:, :3, :3] = R
    about[:, :3, 3] = nose - R @ nose + t                # turn about the nose tip, then move with it
    transforms = rest[None] @ about
    if not np.all(np.isfinite(transforms)):
        raise FaceDriveError("the head's motion came out as NaN: the tracked eye corners and nose tip do not "
                             "make a head in some frames")
    note = (f"head motion: turns up to {pose.degrees.max():.0f}° from the neutral frame, toward the camera "
            f"from the clip's focal length ({cam.focal_length:.0f} mm on a {cam.sensor_width:.0f} mm sensor: "
            "set the real one in the Clip Editor ▸ Track ▸ Camera)")
    if not pose.ok.all():
        note += f"; no pose on {int((~pose.ok).sum())} frame(s), taken from their neighbours"
    scale = np.array(obj.matrix_basis.to_scale())
    if np.ptp(np.abs(scale)) > 1e-6 * np.abs(scale).max():
        note += "; the object's scale is not the same on all axes, so its turns are approximate (apply the scale)"
    return HeadMotion(transforms=transforms, rest=rest, note=note)


def written(obj, motion: HeadMotion) -> None:
    """Keep the transform under the motion just written."""
    s = obj.facedrive
    s.pose_rest = [float(x) for x in motion.rest.ravel()]
    s.has_pose = True


def put_back(obj) -> None:
    """The object's own transform again, where head motion was written (its curves are gone)."""
    s = obj.facedrive
    if s.has_pose:
        from mathutils import Matrix

        obj.matrix_basis = Matrix(np.array(s.pose_rest, dtype=np.float64).reshape(4, 4).tolist())
        s.has_pose = False


__all__ = ["HeadMotion", "plan", "written", "put_back", "own_transform"]
