"""Rows of the shape-key mapping (the panel's + and ×)."""
from __future__ import annotations

import bpy
from bpy.props import IntProperty

from ..facedrive_addon import keydrive, rig_io
from .fit import face_poll


class FACEDRIVE_OT_key_map_add(bpy.types.Operator):
    """Add a row to the shape-key mapping (the default mapping's rows first, where there are none yet)"""

    bl_idname = "facedrive.key_map_add"
    bl_label = "Add Mapping Row"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        s = obj.facedrive
        default = keydrive.default_map(obj)
        if not len(s.key_map) and default:
            keydrive.set_map(obj, default)
        else:
            row = s.key_map.add()
            row.curve, row.gain = "mouth", 1.0         # its key chosen next, in the row
        keydrive.mapping_changed(obj)
        return {"FINISHED"}


class FACEDRIVE_OT_key_map_extra(bpy.types.Operator):
    """Map the extra channels (each side's smile and stretch, the pucker, the jaw and lips sideways, the
    inner and each outer brow) to their own ARKit keys, in place of the face and brow curves (the jaw and
    eyes stay); the rows replace the mapping's"""

    bl_idname = "facedrive.key_map_extra"
    bl_label = "Use Extra Channels"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        from ..facedrive_addon.core import arkit

        obj = rig_io.active_face(context)
        rows = keydrive.default_map(obj, arkit.EXTRA_MAPPING)
        if not rows:
            self.report({"ERROR"}, f"'{obj.name}' has no shape key named after ARKit's shapes to map")
            return {"CANCELLED"}
        keydrive.set_map(obj, rows)
        keydrive.mapping_changed(obj)
        self.report({"INFO"}, f"{len(rows)} rows: the extra channels on {len({r[1] for r in rows})} keys")
        return {"FINISHED"}


class FACEDRIVE_OT_key_map_remove(bpy.types.Operator):
    """Remove this row from the shape-key mapping (its key is then driven by the other rows, or not at all)"""

    bl_idname = "facedrive.key_map_remove"
    bl_label = "Remove Mapping Row"
    bl_options = {"REGISTER", "UNDO"}

    index: IntProperty(default=-1, options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return face_poll(cls, context)

    def execute(self, context):
        obj = rig_io.active_face(context)
        s = obj.facedrive
        if not 0 <= self.index < len(s.key_map):
            return {"CANCELLED"}
        s.key_map.remove(self.index)
        keydrive.mapping_changed(obj)
        return {"FINISHED"}
