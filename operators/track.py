"""Track the fifteen points through the scene's active clip."""
from __future__ import annotations

import bpy

from ..facedrive_addon import workflow
from ..facedrive_addon.guard import all_or_nothing
from ._modal import ModalJobMixin


def active_clip(context):
    """The clip to work on: the Clip Editor's this panel is in, the scene's active clip, or the clip of
    a Clip Editor open in the window (the user opened it there)."""
    space = getattr(context, "space_data", None)
    clip = getattr(space, "clip", None) if space is not None and space.type == "CLIP_EDITOR" else None
    clip = clip or context.scene.active_clip
    if clip is None:
        screen = getattr(context, "screen", None)
        for area in screen.areas if screen is not None else ():
            if area.type == "CLIP_EDITOR" and area.spaces.active.clip is not None:
                return area.spaces.active.clip
    return clip


class FACEDRIVE_OT_track_clip(ModalJobMixin, bpy.types.Operator):
    """Track the fifteen facial feature points through the active movie clip (tracks P1 … P14, N).
    Markers you placed or moved by hand are kept and taken as truth"""

    bl_idname = "facedrive.track_clip"
    bl_label = "Track Face"
    bl_options = {"REGISTER", "UNDO"}
    _label = "FaceDrive tracking"

    @classmethod
    def poll(cls, context):
        if active_clip(context) is None:
            cls.poll_message_set("No movie clip: open one in the Clip Editor or set the scene's active clip")
            return False
        return True

    def make_job(self, context):
        return workflow.TrackJob(active_clip(context), mirrored=context.scene.facedrive.mirrored,
                                 settings=workflow.tracker_settings(context.scene))

    def finish(self, context, job):
        warnings = job.check(context.scene.facedrive.max_lost)
        with all_or_nothing(None, context.scene, job.clip, "Track Face"):
            job.apply()
        return "; ".join([job.summary()] + warnings)
