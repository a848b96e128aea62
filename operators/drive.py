"""Track & Drive (the one button, SPEC §7) and switching driving on and off."""
from __future__ import annotations

import bpy

from ..facedrive_addon import keydrive, rig_io, workflow
from ..facedrive_addon.errors import FaceDriveError
from ._modal import ModalJobMixin, report_failure
from .fit import face_poll
from .track import active_clip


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
        rig_io.check_face_object(obj)
        loaded = False
        if self.clip_path:
            clip, loaded = workflow.load_clip(self.clip_path)
        else:
            clip = active_clip(context)
            if clip is None:
                raise FaceDriveError("no movie clip: open one in the Clip Editor, set the scene's active clip, "
                                     "or pass clip_path")
        try:
            return workflow.TrackAndDriveJob(context, obj, clip, loaded)
        except Exception:
            if loaded:
                workflow.discard_clip(clip)
            raise

    def finish(self, context, job):
        short, detail = job.apply()
        return short

    def discard(self, job):
        if job is not None:
            job.discard()


class FACEDRIVE_OT_drive(bpy.types.Operator):
    """Drive the active face mesh from its curves on every frame (or stop driving it)"""

    bl_idname = "facedrive.drive"
    bl_label = "Drive"
    bl_options = {"REGISTER", "UNDO"}

    enable: bpy.props.BoolProperty(name="Enable", default=True)

    @classmethod
    def poll(cls, context):
        obj = rig_io.active_face(context)
        by_keys = obj is not None and obj.type == "MESH" and keydrive.uses_keys(obj)   # no muscle rig needed
        return face_poll(cls, context, need_rig=not by_keys)

    def execute(self, context):
        obj = rig_io.active_face(context)
        if not self.enable:
            obj.facedrive.driving = False
            self.report({"INFO"}, f"'{obj.name}' is no longer driven (its last pose stays in the shape key)")
            return {"FINISHED"}
        try:
            msg = workflow.drive(obj, context.scene)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        self.report({"INFO"}, msg)
        return {"FINISHED"}
