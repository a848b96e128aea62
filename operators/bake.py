"""Bake the driven face into plain shape keys (plays and renders without FaceDrive)."""
from __future__ import annotations

import bpy

from ..facedrive_addon import baking, rig_io
from .fit import face_poll


class FACEDRIVE_OT_bake(bpy.types.Operator):
    """Bake the driven face over the scene's frame range into shape keys keyed per frame (one per
    muscle, sampled keys for the jaw and the eyelids): the scene then plays and renders the same
    without the add-on"""

    bl_idname = "facedrive.bake"
    bl_label = "Bake to Shape Keys"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context, need_rig=True)

    def execute(self, context):
        obj, scene = rig_io.active_face(context), context.scene
        try:
            msg = baking.bake(obj, scene, scene.frame_start, scene.frame_end)
        except (ValueError, rig_io.RigError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        obj.facedrive.status = msg
        self.report({"INFO"}, msg)
        return {"FINISHED"}
