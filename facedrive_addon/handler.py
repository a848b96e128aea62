"""The per-frame handler: every driving face object is deformed from its evaluated curve values.

A frame's deformation is a pure function of the frame: the five curve properties as animation
evaluated them on this frame (the fit, plus any hand overrides), the per-muscle gains, and for the
crank modes the crank angle of the frame. It is written into the object's dedicated shape key
(:func:`.rig_io.drive_key`); Basis and vertices are never touched.

An object whose fit's NLA track was deleted (and whose active action keys no curve) would stand
still without a word: that stops driving with the reason, like any other problem.

An exception while driving an object is reported once (console and the object's status), and that
object stops driving; it never repeats on every frame.
"""
from __future__ import annotations

import sys

import bpy
import numpy as np
from bpy.app.handlers import persistent

from . import fcurves, rig_io
from .core.curves import CURVE_PROPS
from .core.linkage import FRAME_LOCAL_MODES, crank_continuous
from .errors import FaceDriveError

CRANK_PROP = "fd_crank"
"""Crank angle θ2 per frame (radians), keyed by the fit for the curve-driven jaw mode."""

_buffers: dict = {}
_busy = False


def curve_values(obj) -> np.ndarray:
    """The five curve values of ``obj`` (pass the evaluated object) on the current frame (0 where missing)."""
    return np.array([float(obj.get(p, 0.0)) for p in CURVE_PROPS], dtype=np.float64)


def crank_for(obj, scene, drv, values_of=None):
    """θ2 for the object's jaw mode on the scene's current frame (None: follow the mouth curve)."""
    mode = obj.facedrive.jaw_mode
    if mode in FRAME_LOCAL_MODES or drv.rig.jaw is None:
        return None
    if mode == "CONTINUOUS":
        fps = scene.render.fps / scene.render.fps_base
        start = obj.get("fd_frame_start", scene.frame_start)
        return float(crank_continuous((scene.frame_current - start) / fps, obj.facedrive.omega))
    return float((values_of or obj).get(CRANK_PROP, 0.0))


def drive_object(obj, scene, depsgraph=None) -> None:
    """Deform one rigged object for the scene's current frame (raises on any problem).

    The curve values are read from the object as ``depsgraph`` evaluated it: while rendering, the
    animation is evaluated on the render's own copies and never reaches the original object.
    """
    drv = rig_io.driver_for(obj)
    kb = rig_io.drive_key(obj)
    if kb is None:
        raise rig_io.RigError(f"the shape key '{obj.facedrive.drive_key or rig_io.DRIVE_KEY}' of '{obj.name}' "
                              "is gone; run Drive again")
    if obj.facedrive.fit_action is not None and fcurves.fit_track(obj) is None and not _keys_curves(obj):
        raise rig_io.RigError(f"the NLA track with the FaceDrive fit of '{obj.name}' was deleted, so its curves "
                              "no longer change: undo the deletion, or run Track & Drive (or Fit Curves) again")
    rest = rig_io.rest_of(obj)
    buf = _buffers.get(obj.as_pointer())
    if buf is None or buf[0] is not drv:
        buf = (drv, rest.copy())                  # the rest pose, overwritten each frame where things move
        _buffers[obj.as_pointer()] = buf
    co = buf[1]
    src = obj.evaluated_get(depsgraph) if depsgraph is not None else obj
    drv.positions(co, curve_values(src), rig_io.gains_of(obj, drv), crank_for(obj, scene, drv, src))
    rig_io.write_key(kb, co)
    kb.id_data.update_tag()       # the shape keys changed, nothing else: Mesh.update() would also drop the
                                  # mesh's own caches (a fifth of a frame at 50k vertices) that stay valid


def _keys_curves(obj) -> bool:
    """Whether the object's active action animates any of the curves (a hand-made performance)."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return False
    paths = {f'["{p}"]' for p in CURVE_PROPS}
    return any(fc.data_path in paths for fc in fcurves.action_fcurves(ad.action))


def forget_buffers() -> None:
    _buffers.clear()


def drive_scene(scene, depsgraph=None) -> None:
    """Drive every face object of the scene that has driving on."""
    global _busy
    if _busy or scene is None:
        return
    _busy = True
    try:
        meshes = {}
        for obj in scene.objects:
            s = getattr(obj, "facedrive", None)
            if s is None or not s.driving or obj.type != "MESH":
                continue
            try:
                other = meshes.get(obj.data.as_pointer())
                if other is not None:
                    raise rig_io.RigError(f"'{obj.name}' shares its mesh with '{other}'; only one can drive it "
                                          "(Object ▸ Relations ▸ Make Single User)")
                meshes[obj.data.as_pointer()] = obj.name
                drive_object(obj, scene, depsgraph)
            except Exception as exc:                   # reported once, then this object stops
                msg = str(exc) if isinstance(exc, FaceDriveError) else f"{exc.__class__.__name__}: {exc}"
                print(f"FaceDrive: stopped driving '{obj.name}': {msg}", file=sys.stderr)
                s.error = msg
                s.status = "stopped: " + msg
                s.driving = False
    finally:
        _busy = False


@persistent
def on_frame_change(scene, depsgraph=None):
    drive_scene(scene, depsgraph)
    # A render evaluated this frame before the handler ran: evaluate again so it sees the new shape.
    if depsgraph is not None and depsgraph.mode == "RENDER" and any(
            getattr(o, "facedrive", None) is not None and o.facedrive.driving for o in scene.objects):
        depsgraph.update()


@persistent
def on_load(_filepath=None):
    """After a file load or undo the objects are new: drop the caches and show the current frame."""
    rig_io.forget()
    _buffers.clear()
    from . import owned

    for obj in bpy.data.objects:                     # a file made by FaceDrive 0.1: adopt what it made
        if obj.type == "MESH" and obj.library is None and getattr(obj, "facedrive", None) is not None:
            try:
                owned.adopt_legacy(obj)
            except Exception as exc:                 # never stop a file from loading
                print(f"FaceDrive: could not read what FaceDrive made on '{obj.name}': {exc}", file=sys.stderr)
    for scene in bpy.data.scenes:
        drive_scene(scene)


_HANDLERS = (
    (bpy.app.handlers.frame_change_post, on_frame_change),
    (bpy.app.handlers.load_post, on_load),
    (bpy.app.handlers.undo_post, on_load),
    (bpy.app.handlers.redo_post, on_load),
)


def register():
    for lst, fn in _HANDLERS:
        for h in [h for h in lst if getattr(h, "__name__", "") == fn.__name__ and
                  getattr(h, "__module__", "") == fn.__module__]:
            lst.remove(h)                                  # never twice, even after a reload
        lst.append(fn)


def unregister():
    for lst, fn in _HANDLERS:
        for h in [h for h in lst if getattr(h, "__name__", "") == fn.__name__ and
                  getattr(h, "__module__", "") == fn.__module__]:
            lst.remove(h)
    rig_io.forget()
    _buffers.clear()
