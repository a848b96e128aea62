"""Track & Drive (the one button, SPEC §7) and switching driving on and off."""
from __future__ import annotations

import os

import bpy
import numpy as np

from ..facedrive_addon import rig_io, workflow
from ..facedrive_addon.workflow import StepError
from ._modal import ModalJobMixin
from .fit import face_poll
from .track import active_clip


class _TrackAndDriveJob:
    """Validate everything, track, then write tracks, rig, curves and the drive key in one go."""

    def __init__(self, context, obj, clip, loaded_clip: bool):
        self.obj, self.clip, self.loaded_clip = obj, clip, loaded_clip
        self.scene = context.scene
        self.landmarks = workflow.prepare_rig(obj) if not obj.facedrive.has_rig else None
        self.track = workflow.TrackJob(clip, mirrored=context.scene.facedrive.mirrored)
        self.total = self.track.total

    @property
    def done(self):
        return self.track.done

    def advance(self, n=1 << 30):
        return self.track.advance(n)

    def close(self):
        self.track.close()

    def apply(self) -> str:
        res = self.track.result()
        if len(res.frames) < 2:
            raise StepError(f"only {len(res.frames)} frame(s) of '{self.clip.name}' could be tracked")
        clip, obj, scene = self.clip, self.obj, self.scene
        scene_frames = workflow.clip_io.scene_frame_of_clip_frame(
            clip, np.array([workflow.clip_io.clip_frame_of_index(clip, i) for i in res.frames]))
        curves = workflow.curves_from_points(res.points_or_nan(), ~res.lost, scene_frames, scene)
        # From here on only writes.
        msgs = [self.track.apply()]
        if self.landmarks is not None:
            msgs.append(workflow.store_rig(obj, self.landmarks))
        msgs.append(workflow.apply_curves(obj, curves, scene, clip.name))
        scene.active_clip = clip
        scene.frame_start, scene.frame_end = int(scene_frames[0]), int(scene_frames[-1])
        scene.frame_set(int(scene_frames[0]))
        workflow.start_driving(obj, scene)
        msg = "; ".join(msgs)
        obj.facedrive.status = msg
        return msg

    def discard(self):
        if self.loaded_clip and self.clip.users == 0:
            bpy.data.movieclips.remove(self.clip)
        self.loaded_clip = False


class FACEDRIVE_OT_track_and_drive(ModalJobMixin, bpy.types.Operator):
    """Track the face in the movie clip, fit the five curves and drive the active face mesh with them
    (setting up its muscle rig first where it has none)"""

    bl_idname = "facedrive.track_and_drive"
    bl_label = "Track & Drive"
    bl_options = {"REGISTER", "UNDO"}
    _label = "FaceDrive Track & Drive"

    clip_path: bpy.props.StringProperty(
        name="Clip", subtype="FILE_PATH", default="",
        description="A movie or image sequence to load as the clip first (default: the scene's active clip)")

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def make_job(self, context):
        obj = rig_io.active_face(context)
        try:
            rig_io.check_face_object(obj)
        except rig_io.RigError as exc:
            raise StepError(str(exc)) from None
        loaded = False
        if self.clip_path:
            path = bpy.path.abspath(self.clip_path)
            if not os.path.exists(path):
                raise StepError(f"no clip at {path!r}")
            n_before = len(bpy.data.movieclips)
            try:
                clip = bpy.data.movieclips.load(path, check_existing=True)
            except RuntimeError as exc:
                raise StepError(f"Blender cannot open {path!r} as a movie clip: {exc}") from None
            loaded = len(bpy.data.movieclips) > n_before
        else:
            clip = active_clip(context)
            if clip is None:
                raise StepError("no movie clip: open one in the Clip Editor, set the scene's active clip, "
                                "or pass clip_path")
        try:
            return _TrackAndDriveJob(context, obj, clip, loaded)
        except (StepError, rig_io.RigError) as exc:
            if loaded and clip.users == 0:
                bpy.data.movieclips.remove(clip)
            raise StepError(str(exc)) from None

    def finish(self, context, job):
        try:
            return job.apply()
        except (StepError, rig_io.RigError) as exc:
            job.discard()
            raise StepError(str(exc)) from None

    def modal(self, context, event):
        result = super().modal(context, event)
        if result == {"CANCELLED"} and self._job is not None:
            self._job.discard()
        return result


class FACEDRIVE_OT_drive(bpy.types.Operator):
    """Drive the active face mesh from its curves on every frame (or stop driving it)"""

    bl_idname = "facedrive.drive"
    bl_label = "Drive"
    bl_options = {"REGISTER", "UNDO"}

    enable: bpy.props.BoolProperty(name="Enable", default=True)

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context, need_rig=True)

    def execute(self, context):
        obj = rig_io.active_face(context)
        if not self.enable:
            obj.facedrive.driving = False
            self.report({"INFO"}, f"'{obj.name}' is no longer driven (its last pose stays in the shape key)")
            return {"FINISHED"}
        try:
            if not obj.facedrive.has_rig:
                workflow.setup_rig(obj)
            workflow.start_driving(obj, context.scene)
        except (StepError, rig_io.RigError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, f"driving '{obj.name}'")
        return {"FINISHED"}
