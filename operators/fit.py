"""Fit the five curves from the clip's point tracks onto the face object."""
from __future__ import annotations

import bpy

from ..facedrive_addon import rig_io
from ..facedrive_addon.workflow import fit_from_clip
from ._modal import report_failure
from .track import active_clip


def face_poll(cls, context, need_rig=False) -> bool:
    try:
        rig_io.check_face_object(rig_io.active_face(context), need_rig=need_rig)
    except rig_io.RigError as exc:
        cls.poll_message_set(str(exc)[0].upper() + str(exc)[1:])
        return False
    return True


class FACEDRIVE_OT_fit_curves(bpy.types.Operator):
    """Compute the five curves (mouth, eyes, face, brows) from the clip's point tracks and key them on
    the active face object's properties fd_mouth … fd_brow, with the raw samples beside them"""

    bl_idname = "facedrive.fit_curves"
    bl_label = "Fit Curves"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        if active_clip(context) is None:
            cls.poll_message_set("No movie clip: open one in the Clip Editor or set the scene's active clip")
            return False
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        try:
            msg = fit_from_clip(obj, active_clip(context), context.scene)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        obj.facedrive.status = msg.split(" (")[0]
        obj.facedrive.details = msg
        self.report({"INFO"}, msg)
        return {"FINISHED"}
