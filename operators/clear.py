"""Remove what FaceDrive added to the face object."""
from __future__ import annotations

import bpy

from ..facedrive_addon import rig_io, workflow
from ._modal import report_failure
from .fit import face_poll


class FACEDRIVE_OT_clear(bpy.types.Operator):
    """Remove what FaceDrive made on the active face (its shape keys, curves, fit track, rig and landmark
    empties) and set back the scene's frame range; your own shape keys, properties, the landmarks that
    came with the mesh and the clip's tracks stay"""

    bl_idname = "facedrive.clear"
    bl_label = "Clear FaceDrive"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        try:
            msg = workflow.clear(obj, context.scene)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        self.report({"INFO"}, msg)
        return {"FINISHED"}
