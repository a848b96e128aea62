"""Bake the driven face into plain shape keys (plays and renders without FaceDrive)."""
from __future__ import annotations

import bpy

from ..facedrive_addon import baking, rig_io
from ..facedrive_addon.errors import FaceDriveError
from ..facedrive_addon.guard import all_or_nothing
from ._modal import report_failure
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
            if scene.frame_end < scene.frame_start:
                raise FaceDriveError(f"the scene's frame range {scene.frame_start}…{scene.frame_end} is empty: "
                                     "set an end frame after the start")
            with all_or_nothing(obj, scene, None, "Bake to Shape Keys"):
                msg = baking.bake(obj, scene, scene.frame_start, scene.frame_end)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        obj.facedrive.status = msg
        self.report({"INFO"}, msg)
        return {"FINISHED"}


class FACEDRIVE_OT_bake_arkit(bpy.types.Operator):
    """Make the ARKit shape keys the rig can make (jawOpen, eyeBlinkLeft/Right, mouthSmileLeft/Right,
    browInnerUp, browOuterUpLeft/Right) as shape keys of the mesh, so that any tool that drives ARKit
    shapes (a Live Link Face capture, Import ARKit CSV) can drive it"""

    bl_idname = "facedrive.bake_arkit"
    bl_label = "Bake ARKit Shape Keys"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context, need_rig=True)

    def execute(self, context):
        obj, scene = rig_io.active_face(context), context.scene
        try:
            with all_or_nothing(obj, scene, None, self.bl_label):
                msg = baking.bake_arkit(obj)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        obj.facedrive.status = msg
        self.report({"INFO"}, msg)
        return {"FINISHED"}
