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


class FACEDRIVE_OT_goto_neutral(bpy.types.Operator):
    """Go to the frame the last fit measured the curves from, to see the face it took as at rest"""

    bl_idname = "facedrive.goto_neutral"
    bl_label = "Go to Neutral"
    bl_options = {"REGISTER"}

    @classmethod
    def poll(cls, context):
        from ..facedrive_addon import fcurves

        obj = rig_io.active_face(context)
        if obj is None or obj.type != "MESH" or fcurves.fit_action(obj) is None:
            cls.poll_message_set("The active object has no fitted curves yet")
            return False
        return True

    def execute(self, context):
        context.scene.frame_set(rig_io.active_face(context).facedrive.neutral_frame)
        return {"FINISHED"}


class FACEDRIVE_OT_set_neutral(bpy.types.Operator):
    """Take the current frame as the neutral one (Neutral: Frame) for the next fit: scrub to a frame where
    the face is at rest, then fit again"""

    bl_idname = "facedrive.set_neutral"
    bl_label = "Set Neutral Here"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return FACEDRIVE_OT_goto_neutral.poll(context)

    def execute(self, context):
        from ..facedrive_addon import fcurves

        obj = rig_io.active_face(context)
        first = int(round(fcurves.fitted_series(obj, 0)[0][0]))      # the fit's first analysed frame
        offset = context.scene.frame_current - first
        if offset < 0:
            self.report({"ERROR"}, f"frame {context.scene.frame_current} is before the clip's first tracked frame "
                                   f"({first}): go to a frame of the clip")
            return {"CANCELLED"}
        s = context.scene.facedrive
        s.neutral_mode, s.neutral_offset = "FRAME", offset
        self.report({"INFO"}, f"neutral frame set to {context.scene.frame_current} ({offset} after the clip's first "
                              "tracked frame): fit again (Fit Curves) to measure from it")
        return {"FINISHED"}
