"""The head's own motion on the face object (the scene's *Head Motion* setting).

The pose of every frame (:mod:`.core.pose`, relative to the neutral frame, which is taken as seen from
the front) turns the object about its nose tip and moves it with the nose tip, from the transform the
object had when the motion was first written. That transform is kept (``facedrive.pose_rest``): a
second Track & Drive starts from it again instead of from a frame of the first one's motion, and Clear
(or a fit written without Head Motion) puts it back. The curves are location and rotation F-curves in
the fit's action, so they sit in the same NLA strip as the five curves.

With a *Head Rig* and *Head Bone* set on the face object, the same motion goes onto that pose bone
instead (a character whose head is a bone): its location and rotation F-curves, in the bone's rotation
mode, in an action of the armature's own, as a strip of an NLA track "FaceDrive fit" on the armature
(an NLA track holds one ID's action: the armature's cannot sit in the face object's). The bone turns
about the face's nose tip as the object would, from its rest pose under its parents (the motion is
relative to the neutral frame, where the bone is at rest); the face object stays where it is, and a
mesh parented to the bone or deformed by it follows. Clear removes that track and action.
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
    """The object's matrix_basis per frame (nothing written yet) and what the report says about it; with a
    head bone, that bone's matrix_basis per frame instead (``transforms`` None)."""

    transforms: np.ndarray | None   # (F, 4, 4)
    rest: np.ndarray                # (4, 4) the object's own transform under the motion
    note: str
    rig: object = None              # the armature of the head bone, or None
    bone: str = ""
    bases: np.ndarray | None = None  # (F, 4, 4) the bone's matrix_basis per frame


def head_bone(obj):
    """The face object's Head Rig and Head Bone, checked: (armature, bone name), or (None, "") for none.

    Raises
    ------
    FaceDriveError
        A bone named that the rig does not have, a rig not usable (linked), or a bone without a rig.
    """
    s = obj.facedrive
    rig, bone = s.head_rig, s.head_bone
    if rig is None:
        if bone:
            raise FaceDriveError(f"Head Bone is '{bone}' but no Head Rig is set on '{obj.name}': choose the armature, "
                                 "or clear the bone to move the face object itself")
        return None, ""
    if rig.type != "ARMATURE":
        raise FaceDriveError(f"the Head Rig '{rig.name}' is not an armature")
    if rig.library is not None:
        raise FaceDriveError(f"the Head Rig '{rig.name}' is linked from another file, so its bone cannot be keyed "
                             "here: make it local (Object ▸ Relations ▸ Make Local) or a library override")
    if not bone:
        raise FaceDriveError(f"Head Rig '{rig.name}' is set but no Head Bone: choose the bone that carries the head")
    if bone not in rig.pose.bones:
        raise FaceDriveError(f"the Head Rig '{rig.name}' has no bone named '{bone}': choose the head's bone under "
                             "Head Motion, or clear the Rig to move the face object itself")
    return rig, bone


def _bone_bases(obj, rig, bone: str, about: np.ndarray) -> np.ndarray:
    """The bone's matrix_basis per frame that turns and moves the head as ``about`` (the face object's
    motion in object space, per frame) does, about the same nose tip in the world."""
    from mathutils import Matrix

    pb = rig.pose.bones[bone]
    A = np.array(rig.matrix_world, dtype=np.float64)
    B0 = np.array(rig.convert_space(pose_bone=pb, matrix=Matrix.Identity(4), from_space="LOCAL",
                                    to_space="POSE"), dtype=np.float64)       # the bone at rest under its parents
    O = np.array(obj.matrix_world, dtype=np.float64)
    if obj.parent == rig and obj.parent_type == "BONE" and obj.parent_bone == bone:
        # A face parented to the bone stands where the bone's current pose has it: take the face where the
        # bone at rest puts it (a second fit must not start from a frame of the first one's motion).
        now = np.array(pb.matrix, dtype=np.float64)
        O = A @ B0 @ np.linalg.inv(now) @ np.linalg.inv(A) @ O
    to_rig = np.linalg.inv(A) @ O                                              # object → armature space
    from_rig = np.linalg.inv(to_rig)
    out = np.empty_like(about)
    for k, m in enumerate(about):
        pose = to_rig @ m @ from_rig @ B0
        out[k] = np.array(rig.convert_space(pose_bone=pb, matrix=Matrix(pose.tolist()), from_space="POSE",
                                            to_space="LOCAL"), dtype=np.float64)
    return out


def own_transform(obj) -> np.ndarray:
    """The object's own transform: the one kept under written head motion, else its current one."""
    s = obj.facedrive
    if s.has_pose:
        return np.array(s.pose_rest, dtype=np.float64).reshape(4, 4)
    return np.array(obj.matrix_basis, dtype=np.float64)


def measure_pose(points, valid, neutral: int, clip):
    """The head's pose in every frame of tracked points (F, 15, 2) with gaps (``valid``), as the clip's
    camera sees it, relative to the ``neutral`` frame, smoothed (:func:`.core.pose.smooth_pose`). Raises
    ValueError where no pose can be measured."""
    bridged, _ = bridge_gaps(points, valid)
    focal, centre = clip_io.clip_camera(clip)
    pose = head_pose(bridged, neutral, centre=centre, focal_px=focal)
    return smooth_pose(pose, np.arange(len(bridged), dtype=np.float64))


def plan(obj, points, valid, neutral: int, clip, landmarks) -> HeadMotion:
    """The head motion of tracked points (F, 15, 2) for the object with these landmarks (object space)."""
    cam = clip.tracking.camera
    try:
        pose = measure_pose(points, valid, neutral, clip)
        frame = face_frame(landmarks)
    except ValueError as exc:
        raise FaceDriveError(f"the head's motion cannot be measured: {exc}") from None
    rig, bone = head_bone(obj)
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
    if rig is not None:
        bases = _bone_bases(obj, rig, bone, about)
        if not np.all(np.isfinite(bases)):
            raise FaceDriveError(f"the head's motion on bone '{bone}' of '{rig.name}' came out as NaN (a bone or "
                                 "armature scaled to nothing?)")
        return HeadMotion(transforms=None, rest=rest, note=note + f"; on bone '{bone}' of '{rig.name}'", rig=rig,
                          bone=bone, bases=bases)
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


__all__ = ["HeadMotion", "measure_pose", "plan", "written", "put_back", "own_transform", "head_bone"]
