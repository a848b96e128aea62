"""Export the capture as ARKit weights in a Live Link Face CSV (other tools read it)."""
from __future__ import annotations

import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from ..facedrive_addon import arkit_io, fcurves, rig_io
from ._modal import report_failure
from .fit import face_poll


class FACEDRIVE_OT_export_live_link(bpy.types.Operator, ExportHelper):
    """Write the active face's curves over the scene's frame range as ARKit blendshape weights, with the
    head's yaw, pitch and roll, in a Live Link Face CSV (mouth → jawOpen, eyes → eyeBlink, face →
    mouthSmile, brows → browInnerUp and browOuterUp; the other ARKit shapes at 0)"""

    bl_idname = "facedrive.export_live_link"
    bl_label = "Export ARKit CSV"
    bl_options = {"REGISTER"}

    filename_ext = ".csv"
    filter_glob: StringProperty(default="*.csv", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        if not face_poll(cls, context):
            return False
        if fcurves.fit_action(rig_io.active_face(context)) is None:
            cls.poll_message_set("The active face has no FaceDrive curves yet: Track & Drive first")
            return False
        return True

    def execute(self, context):
        obj = rig_io.active_face(context)
        try:
            msg = arkit_io.export_live_link(obj, context.scene, bpy.path.abspath(self.filepath))
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        self.report({"INFO"}, msg)
        return {"FINISHED"}
