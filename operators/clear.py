"""Remove everything FaceDrive added to the face object."""
from __future__ import annotations

import bpy

from ..facedrive_addon import rig_io, workflow
from .fit import face_poll


class FACEDRIVE_OT_clear(bpy.types.Operator):
    """Remove FaceDrive's shape key, curves, fit track, rig and landmarks from the active face; its
    geometry is then exactly as before (the clip's tracks stay)"""

    bl_idname = "facedrive.clear"
    bl_label = "Clear FaceDrive"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        workflow.clear(obj)
        self.report({"INFO"}, f"removed FaceDrive from '{obj.name}'")
        return {"FINISHED"}
