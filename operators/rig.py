"""The face and its rig: add the sample head, add landmark empties, build the rig from them."""
from __future__ import annotations

import bpy
import numpy as np

from ..facedrive_addon import owned, rig_io, workflow
from ..facedrive_addon.core.landmarks import LANDMARK_IDS
from ..facedrive_addon.guard import all_or_nothing
from ._modal import report_failure
from .fit import face_poll


class FACEDRIVE_OT_add_sample_head(bpy.types.Operator):
    """Add FaceDrive's sample head (made by code: split lips, eyelids over eyeballs, brows, jaw) with
    its landmarks, ready for Track & Drive"""

    bl_idname = "facedrive.add_sample_head"
    bl_label = "Sample Head"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from ..facedrive_addon.sample import add_sample_head

        for o in context.selected_objects:
            o.select_set(False)
        try:
            obj = add_sample_head(context.collection)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        obj.location = context.scene.cursor.location
        obj.select_set(True)
        context.view_layer.objects.active = obj
        self.report({"INFO"}, f"added '{obj.name}' ({len(obj.data.vertices)} vertices)")
        return {"FINISHED"}


class FACEDRIVE_OT_add_landmarks(bpy.types.Operator):
    """Add the rig's landmarks as empties on the active face (from its rig, or guessed from the
    geometry): move them onto the face, then Set Up Rig"""

    bl_idname = "facedrive.add_landmarks"
    bl_label = "Add Landmarks"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        if workflow.landmarks_from_empties(obj):
            self.report({"INFO"}, f"'{obj.name}' already has landmark empties: move them, then Set Up Rig")
            return {"CANCELLED"}
        guessed = not rig_io.has_rig(obj)
        try:
            rest = rig_io.rest_positions(obj)
            found = rig_io.guess_landmarks(obj) if guessed else None
            lm = found.landmarks if guessed else rig_io.landmarks_of(obj)
        except ValueError as exc:
            self.report({"ERROR"}, f"No landmarks can be guessed on '{obj.name}': {exc}")
            return {"CANCELLED"}
        # The empties are children: their size is in the mesh's own units, whatever the object's scale
        # (a negative scale too).
        size = float(np.ptp(rest, axis=0).max()) * 0.015 or 0.01
        try:
            with all_or_nothing(obj, context.scene, None, "Add Landmarks"):
                for lid in LANDMARK_IDS:
                    e = bpy.data.objects.new(rig_io.landmark_label(lid), None)
                    check = guessed and lid in found.unsure
                    e.empty_display_type = "CUBE" if check else "SPHERE"        # the ones to check first
                    e.empty_display_size = size
                    e[rig_io.LANDMARK_EMPTY_PROP] = lid
                    if check:
                        e[rig_io.LANDMARK_CHECK_PROP] = True
                    e.parent = obj
                    e.location = lm[lid]
                    for coll in obj.users_collection:
                        coll.objects.link(e)
                    owned.own(obj, owned.OBJECT, e.name, e)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        what = "from the rig"
        if guessed:
            what = f"found on the geometry; check {', '.join(found.unsure) or 'them'} first"
            what += f": {'; '.join(found.notes)}" if found.notes else ""
        self.report({"INFO"}, f"added {len(LANDMARK_IDS)} landmarks on '{obj.name}' ({what})")
        return {"FINISHED"}


class FACEDRIVE_OT_setup_rig(bpy.types.Operator):
    """Build the muscle rig (Waters muscles, jaw linkage, eyelids) of the active face from its landmarks"""

    bl_idname = "facedrive.setup_rig"
    bl_label = "Set Up Rig"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        try:
            msg = workflow.setup_rig(obj, context.scene)
        except Exception as exc:
            return report_failure(self, exc, self.bl_label)
        obj.facedrive.status = msg
        if obj.facedrive.driving:
            from ..facedrive_addon import handler

            handler.drive_scene(context.scene)
        self.report({"INFO"}, msg)
        return {"FINISHED"}
