"""register() / unregister() of the whole add-on: property groups, operators, panels, the handler."""
from __future__ import annotations

import bpy

from . import handler, overlay, props


def _classes():
    from .. import operators, panels

    return props.classes + operators.classes + panels.classes


def _add_menu(self, context):
    self.layout.operator("facedrive.add_sample_head", text="FaceDrive Sample Head", icon="MESH_MONKEY")


def register():
    for cls in _classes():
        bpy.utils.register_class(cls)
    props.register()
    handler.register()
    overlay.register()
    bpy.types.VIEW3D_MT_mesh_add.append(_add_menu)


def unregister():
    bpy.types.VIEW3D_MT_mesh_add.remove(_add_menu)
    overlay.unregister()
    handler.unregister()
    props.unregister()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
