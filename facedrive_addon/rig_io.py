"""The rig of a face object in Blender: landmarks stored on the object, the driver built from them.

What is saved in the .blend is small and plain: the landmarks (``object["facedrive_landmarks"]``,
object space) and the settings in ``object.facedrive``. The :class:`~.core.drive.FaceDriver`
(muscle fields, jaw and lid rotors) is rebuilt from them and the mesh's Basis when first needed in a
session (a fraction of a second) and cached per object and mesh.

The deformation goes into a dedicated shape key, :data:`DRIVE_KEY`, at value 1 relative to the
Basis: the user's geometry (Basis, mesh vertices) is never written.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .core.drive import FaceDriver
from .core.landmarks import LANDMARK_IDS, LANDMARK_NAMES, check_landmarks
from .core.rigdef import DEFAULT_DEFINITION, build_rig

LANDMARKS_PROP = "facedrive_landmarks"
CREATED_BASIS_PROP = "facedrive_created_basis"
DRIVE_KEY = "FaceDrive"
EXCLUDE_GROUP = "FaceDrive exclude"
LANDMARK_EMPTY_PROP = "facedrive_landmark"

_cache: dict = {}


class RigError(ValueError):
    """A face object that cannot carry (or has lost) its rig; the message says what to do."""


def active_face(context):
    """The active object, also where the context has no ``active_object`` (timers, some scripts)."""
    obj = getattr(context, "active_object", None)
    if obj is None and getattr(context, "view_layer", None) is not None:
        obj = context.view_layer.objects.active
    return obj


def check_face_object(obj, need_rig: bool = False) -> None:
    """Raise :class:`RigError` unless ``obj`` is a local, editable mesh object (with a rig if asked)."""
    if obj is None:
        raise RigError("no active object: select the face mesh")
    if obj.type != "MESH":
        raise RigError(f"'{obj.name}' is a {obj.type.lower()}, not a mesh: select the face mesh")
    if obj.library is not None or obj.data.library is not None:
        raise RigError(f"'{obj.name}' is linked from {obj.library.filepath if obj.library else obj.data.library.filepath}"
                       " and cannot be changed here: make it local first (Object ▸ Relations ▸ Make Local)")
    if len(obj.data.vertices) < 4:
        raise RigError(f"'{obj.name}' has {len(obj.data.vertices)} vertices: not a face mesh")
    if need_rig and not has_rig(obj):
        raise RigError(f"'{obj.name}' has no FaceDrive rig: run Set Up Rig (or Track & Drive) first")


def has_rig(obj) -> bool:
    return obj is not None and obj.type == "MESH" and LANDMARKS_PROP in obj.keys()


def landmarks_of(obj) -> dict:
    raw = obj[LANDMARKS_PROP]
    return {k: np.array(raw[k], dtype=np.float64) for k in raw.keys()}


def store_landmarks(obj, landmarks: dict) -> None:
    """Validate (named errors) and store the landmarks on the object (object space)."""
    q = check_landmarks(landmarks)
    obj[LANDMARKS_PROP] = {k: [float(x) for x in v] for k, v in q.items()}


def rest_positions(obj) -> np.ndarray:
    """The rest shape: the Basis (reference key) if the mesh has shape keys, else the vertices; (N, 3) float32."""
    me = obj.data
    n = len(me.vertices)
    co = np.empty(n * 3, dtype=np.float32)
    keys = me.shape_keys
    if keys is not None and keys.reference_key is not None:
        keys.reference_key.data.foreach_get("co", co)
    else:
        me.vertices.foreach_get("co", co)
    return co.reshape(n, 3)


def mesh_edges(me) -> np.ndarray:
    e = np.empty(len(me.edges) * 2, dtype=np.int64)
    me.edges.foreach_get("vertices", e)
    return e.reshape(-1, 2)


def exclude_mask(obj) -> np.ndarray | None:
    """Vertices in the vertex group "FaceDrive exclude" (teeth, tongue, eyeballs: no muscle moves them)."""
    vg = obj.vertex_groups.get(EXCLUDE_GROUP)
    if vg is None:
        return None
    mask = np.zeros(len(obj.data.vertices), bool)
    gi = vg.index
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group == gi and g.weight > 0.0:
                mask[v.index] = True
    return mask


def _jaw_settings(obj):
    s = obj.facedrive
    return float(s.jaw_alpha), s.jaw_mode, float(s.omega)


def driver_for(obj) -> FaceDriver:
    """The cached driver of a rigged object, rebuilt when the mesh or the landmarks changed."""
    me = obj.data
    lm = obj[LANDMARKS_PROP]
    key = (obj.as_pointer(), me.as_pointer(), len(me.vertices),
           tuple(tuple(lm[k]) for k in sorted(lm.keys())))
    entry = _cache.get(obj.as_pointer())
    if entry is None or entry[0] != key:
        rest = rest_positions(obj)
        try:
            rig = build_rig(rest, landmarks_of(obj), DEFAULT_DEFINITION, exclude=exclude_mask(obj),
                            edges=mesh_edges(me))
        except ValueError as exc:
            raise RigError(f"the rig of '{obj.name}' cannot be built: {exc}") from exc
        drv = FaceDriver(rest, rig)
        entry = (key, drv, rest)
        _cache[obj.as_pointer()] = entry
    drv = entry[1]
    alpha, mode, omega = _jaw_settings(obj)
    jaw = drv.rig.jaw
    if jaw is not None and (jaw.alpha, jaw.mode, jaw.omega) != (alpha, mode, omega):
        drv.rig = dataclasses.replace(drv.rig, jaw=dataclasses.replace(jaw, alpha=alpha, mode=mode, omega=omega))
    return drv


def rest_of(obj) -> np.ndarray:
    """The rest positions the object's driver was built on (call right after :func:`driver_for`,
    which has checked the cache is current; the per-frame handler does not check twice)."""
    entry = _cache.get(obj.as_pointer())
    if entry is None:
        driver_for(obj)
        entry = _cache[obj.as_pointer()]
    return entry[2]


def forget(obj=None) -> None:
    """Drop cached drivers (of one object, or all)."""
    if obj is None:
        _cache.clear()
    else:
        _cache.pop(obj.as_pointer(), None)


def sync_gains(obj) -> None:
    """Make ``obj.facedrive.gains`` list the rig's muscles (keeping gains the user set)."""
    drv = driver_for(obj)
    names = drv.rig.muscle_names
    gains = obj.facedrive.gains
    have = {g.name: g.gain for g in gains}
    gains.clear()
    for n in names:
        g = gains.add()
        g.name = n
        g.gain = have.get(n, 1.0)


def gains_of(obj, drv: FaceDriver) -> np.ndarray:
    g = drv.rig.default_gains().copy()
    names = drv.rig.muscle_names
    index = {n: i for i, n in enumerate(names)}
    for item in obj.facedrive.gains:
        i = index.get(item.name)
        if i is not None:
            g[i] = item.gain
    return g


def ensure_drive_key(obj):
    """The dedicated shape key the handler writes (value 1, relative to the Basis); made if missing."""
    me = obj.data
    if me.shape_keys is None:
        obj.shape_key_add(name="Basis", from_mix=False)
        obj[CREATED_BASIS_PROP] = True
    kb = me.shape_keys.key_blocks.get(DRIVE_KEY)
    if kb is None:
        kb = obj.shape_key_add(name=DRIVE_KEY, from_mix=False)
    kb.value = 1.0
    kb.slider_max = 1.0
    kb.relative_key = me.shape_keys.reference_key
    return kb


def remove_drive_key(obj) -> None:
    me = obj.data
    keys = me.shape_keys
    if keys is not None:
        kb = keys.key_blocks.get(DRIVE_KEY)
        if kb is not None:
            obj.shape_key_remove(kb)
        keys = me.shape_keys
        if keys is not None and obj.get(CREATED_BASIS_PROP) and len(keys.key_blocks) == 1:
            obj.shape_key_remove(keys.key_blocks[0])
    if CREATED_BASIS_PROP in obj.keys():
        del obj[CREATED_BASIS_PROP]


def write_key(kb, co: np.ndarray) -> None:
    """Write (N, 3) float32 positions into a shape key by the fastest path the Blender version has."""
    flat = co.reshape(-1)
    points = getattr(kb, "points", None)
    if points is not None:
        points.foreach_set("co", flat)
    else:
        kb.data.foreach_set("co", flat)


def landmark_label(lid: str) -> str:
    return f"FD {lid} {LANDMARK_NAMES[lid]}"


__all__ = ["RigError", "check_face_object", "has_rig", "landmarks_of", "store_landmarks", "rest_positions",
           "driver_for", "forget", "sync_gains", "gains_of", "ensure_drive_key", "remove_drive_key", "write_key",
           "DRIVE_KEY", "LANDMARKS_PROP", "EXCLUDE_GROUP", "LANDMARK_IDS", "landmark_label"]
