"""ARKit captures as Live Link Face CSVs: export FaceDrive's, import one onto ARKit-named shape keys."""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from ..facedrive_addon import arkit_io, fcurves, keydrive, rig_io
from ..facedrive_addon.errors import FaceDriveError
from ..facedrive_addon.guard import all_or_nothing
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
    extra_channels: BoolProperty(
        name="Extra Channels", default=False,
        description="Write the extra channels on their own ARKit shapes (each side's smile and stretch, "
                    "mouthPucker, jawLeft/Right, mouthLeft/Right, the inner and each outer brow) in place of the "
                    "face and brow curves")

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
            msg = arkit_io.export_live_link(obj, context.scene, bpy.path.abspath(self.filepath), self.extra_channels)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        self.report({"INFO"}, msg)
        return {"FINISHED"}


class FACEDRIVE_OT_import_live_link(bpy.types.Operator, ImportHelper):
    """Key the active mesh's shape keys named after ARKit's shapes (jawOpen, eyeBlinkLeft, eyeBlink_L, …)
    from a Live Link Face CSV, one key per scene frame from the scene's start (plain F-curves: the file
    plays and renders without the add-on; Clear FaceDrive removes them)"""

    bl_idname = "facedrive.import_live_link"
    bl_label = "Import ARKit CSV"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".csv"
    filter_glob: StringProperty(default="*.csv", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        if not face_poll(cls, context):
            return False
        if not keydrive.arkit_keys(rig_io.active_face(context), ours_too=True):
            cls.poll_message_set("The active mesh has no shape keys named after ARKit's shapes (jawOpen, …)")
            return False
        return True

    def execute(self, context):
        obj = rig_io.active_face(context)
        path = bpy.path.abspath(self.filepath)
        try:
            try:
                with open(path, encoding="utf-8-sig") as f:
                    text = f.read()
            except (OSError, UnicodeDecodeError) as exc:
                raise FaceDriveError(f"'{path}' cannot be read: {getattr(exc, 'strerror', None) or exc}") from None
            with all_or_nothing(obj, context.scene, None, self.bl_label):
                msg = arkit_io.import_live_link(obj, context.scene, text, source=f"'{bpy.path.basename(path)}'")
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        obj.facedrive.status = msg
        self.report({"INFO"}, msg)
        return {"FINISHED"}
