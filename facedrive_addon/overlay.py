"""The rig drawn in the 3D Viewport: each linear and sheet muscle as a line from origin to insertion,
each sphincter as its ellipse, on the active face when its "Show Muscles" is on.

Muscle lines are recomputed from the cached driver, so a rebuilt rig (moved landmarks, Set Up Rig)
shows at once; gain changes redrive the face at once (see props).
"""
from __future__ import annotations

import math

import bpy
import numpy as np

from . import rig_io
from .core.muscles import LinearMuscle, SheetMuscle, SphincterMuscle

_handle = None
_COLOURS = {"cheek": (1.0, 0.45, 0.2, 1.0), "mouth": (1.0, 0.2, 0.35, 1.0), "brow": (0.3, 0.7, 1.0, 1.0)}


def muscle_lines(obj) -> list[tuple[str, np.ndarray]]:
    """``[(group, (2K, 3) world-space segment end points)]`` of the object's rig."""
    drv = rig_io.driver_for(obj)
    mw = np.array(obj.matrix_world)
    out = {}
    for rm in drv.rig.muscles:
        m = rm.muscle
        if isinstance(m, (LinearMuscle, SheetMuscle)):
            pts = [np.asarray(m.origin, float), np.asarray(m.insertion, float)]
        elif isinstance(m, SphincterMuscle):
            c, ax, ay = (np.asarray(v, float) for v in (m.centre, m.x_axis, m.y_axis))
            ring = [c + m.semi_x * math.cos(t) * ax + m.semi_y * math.sin(t) * ay
                    for t in np.linspace(0, 2 * math.pi, 33)]
            pts = [p for a, b in zip(ring[:-1], ring[1:]) for p in (a, b)]
        else:
            continue
        out.setdefault(rm.group, []).extend(pts)
    result = []
    for group, pts in out.items():
        p = np.asarray(pts)
        world = p @ mw[:3, :3].T + mw[:3, 3]
        result.append((group, world.astype(np.float32)))
    return result


def _draw():
    import gpu
    from gpu_extras.batch import batch_for_shader

    obj = bpy.context.active_object
    if obj is None or obj.type != "MESH" or not obj.facedrive.show_muscles or not rig_io.has_rig(obj):
        return
    try:
        lines = muscle_lines(obj)
    except Exception:                      # a rig that cannot be built is reported elsewhere
        return
    shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    gpu.state.line_width_set(2.0)
    gpu.state.depth_test_set("NONE")
    for group, pts in lines:
        batch = batch_for_shader(shader, "LINES", {"pos": pts})
        shader.uniform_float("color", _COLOURS.get(group, (1, 1, 0, 1)))
        batch.draw(shader)
    gpu.state.line_width_set(1.0)


def register():
    global _handle
    if not bpy.app.background and _handle is None:
        _handle = bpy.types.SpaceView3D.draw_handler_add(_draw, (), "WINDOW", "POST_VIEW")


def unregister():
    global _handle
    if _handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_handle, "WINDOW")
        _handle = None
