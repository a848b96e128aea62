"""Moving geometry between Blender meshes and plain arrays (the only place that touches mesh data)."""
from __future__ import annotations

import numpy as np


def new_mesh(name: str, vertices, faces, colors=None, color_name: str = "Col"):
    """A new ``bpy.types.Mesh`` from arrays.

    Parameters
    ----------
    vertices : (N, 3) float
    faces : sequence of sequences of int (polygons of any size)
    colors : (N, 4) float, optional
        Linear RGBA per vertex, stored as a POINT/FLOAT_COLOR attribute named ``color_name``.
    """
    import bpy

    v = np.asarray(vertices, dtype=np.float32)
    sizes = np.fromiter((len(f) for f in faces), dtype=np.int32, count=len(faces))
    loops = np.fromiter((i for f in faces for i in f), dtype=np.int32, count=int(sizes.sum()))
    starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32)
    me = bpy.data.meshes.new(name)
    me.vertices.add(len(v))
    me.vertices.foreach_set("co", v.ravel())
    me.loops.add(len(loops))
    me.loops.foreach_set("vertex_index", loops)
    me.polygons.add(len(faces))
    me.polygons.foreach_set("loop_start", starts)
    me.polygons.foreach_set("loop_total", sizes)
    me.update(calc_edges=True)
    me.validate(clean_customdata=False)
    if colors is not None:
        attr = me.color_attributes.new(color_name, "FLOAT_COLOR", "POINT")
        attr.data.foreach_set("color", np.asarray(colors, dtype=np.float32).ravel())
        me.color_attributes.active_color = attr
        me.color_attributes.render_color_index = me.color_attributes.find(color_name)
    return me

