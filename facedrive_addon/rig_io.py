"""The rig of a face object in Blender: landmarks stored on the object, the driver built from them.

What is saved in the .blend is small and plain: the landmarks (``object["facedrive_landmarks"]``,
object space) and the settings in ``object.facedrive``. The :class:`~.core.drive.FaceDriver`
(muscle fields, jaw and lid rotors) is rebuilt from them and the mesh's Basis when first needed in a
session (a fraction of a second) and cached per object and mesh.

The deformation goes into a dedicated shape key, named :data:`DRIVE_KEY` (``FaceDrive.001`` … where
the user has a key of that name), at value 1 relative to the Basis: the user's geometry (Basis, mesh
vertices, their own shape keys) is never written. Which key it is lives in ``object.facedrive``
(see :mod:`.owned`), so a rename does not lose it.
"""
from __future__ import annotations

import numpy as np

from . import owned
from .core.drive import FaceDriver
from .core.landmarks import LANDMARK_IDS, LANDMARK_NAMES, check_landmarks
from .core.rigdef import build_rig, loose_parts_inside
from .errors import FaceDriveError

LANDMARKS_PROP = "facedrive_landmarks"
DRIVE_KEY = "FaceDrive"
EXCLUDE_GROUP = "FaceDrive exclude"
JAW_GROUP = "FaceDrive jaw"
"""A vertex group whose members follow the jaw by their weight (lower teeth, tongue), over the rig's own
jaw weights; vertices outside it keep the rig's."""
LANDMARK_EMPTY_PROP = "facedrive_landmark"
LANDMARK_CHECK_PROP = "facedrive_check"
"""Set on a landmark empty whose place the geometry did not confirm (drawn as a cube; the panel lists them)."""

_cache: dict = {}


class RigError(FaceDriveError):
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
        kind = obj.type.lower().replace("_", " ")
        raise RigError(f"'{obj.name}' is {'an' if kind[0] in 'aeiou' else 'a'} {kind}, not a mesh: select the face mesh")
    if obj.library is not None or obj.data.library is not None:
        raise RigError(f"'{obj.name}' is linked from {obj.library.filepath if obj.library else obj.data.library.filepath}"
                       " and cannot be changed here: make it local first (Object ▸ Relations ▸ Make Local)")
    if len(obj.data.vertices) < 4:
        raise RigError(f"'{obj.name}' has {len(obj.data.vertices)} vertices: not a face mesh")
    if obj.mode == "EDIT":
        raise RigError(f"'{obj.name}' is in Edit Mode: go back to Object Mode first (Tab), so that no edit is lost")
    keys = obj.data.shape_keys
    if keys is not None and not keys.use_relative:
        raise RigError(f"the shape keys of '{obj.name}' are absolute (not relative): FaceDrive adds a relative "
                       "key; switch them to Relative in the Shape Keys panel first")
    if need_rig and not has_rig(obj):
        raise RigError(f"'{obj.name}' has no FaceDrive rig: run Set Up Rig (or Track & Drive) first")


def has_rig(obj) -> bool:
    return obj is not None and obj.type == "MESH" and LANDMARKS_PROP in obj.keys()


def rig_version_note(obj) -> str:
    """The rig's definition version as the panel shows it, and the newest that Set Up Rig would move it to
    (a scene rigged by an earlier release keeps deforming by its own version until then)."""
    from .core.rig_versions import RIG_VERSION

    version = int(obj.facedrive.rig_version)
    if version >= RIG_VERSION:
        return f"version {version}"
    return f"version {version} (Set Up Rig: version {RIG_VERSION})"


def landmarks_of(obj) -> dict:
    """The stored landmarks ``{id: (3,) float64}``; :class:`RigError` (one sentence) if they are not
    a dictionary of 3D positions."""
    raw = obj.get(LANDMARKS_PROP)
    fix = (f"remove the property '{LANDMARKS_PROP}' of '{obj.name}' (Object Properties ▸ Custom Properties), "
           "then Add Landmarks and Set Up Rig")
    if raw is None or not hasattr(raw, "keys"):
        raise RigError(f"the stored landmarks of '{obj.name}' are not a set of named positions: {fix}")
    out = {}
    for k in raw.keys():
        try:
            a = np.array(raw[k], dtype=np.float64)
        except (TypeError, ValueError):
            raise RigError(f"the stored landmark {k} of '{obj.name}' is not a 3D position: {fix}") from None
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise RigError(f"the stored landmark {k} of '{obj.name}' is not a finite 3D position: {fix}")
        out[k] = a
    return out


def store_landmarks(obj, landmarks: dict, own: bool = True) -> None:
    """Validate (named errors) and store the landmarks on the object (object space).

    ``own=False`` for landmarks that come with a mesh (the sample head's): Clear keeps those.
    """
    q = check_landmarks(landmarks)
    value = {k: [float(x) for x in v] for k, v in q.items()}
    if own:
        owned.set_prop(obj, LANDMARKS_PROP, value)
    else:
        obj[LANDMARKS_PROP] = value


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


def guess_landmarks(obj):
    """The landmarks of a face object found on its geometry (:func:`.core.mesh_landmarks.find_landmarks`),
    in its object space (what the rig and the landmark empties use). The search reads the head where it
    stands in the scene, though any axes, size or turn are found, so an importer's axis rotation on the
    object changes nothing; the brows are read from the skin's colour where :func:`skin_colours` finds
    one. Returns the ``FoundLandmarks`` with its landmarks in object space (its notes say where the
    colour came from). Raises ValueError as ``find_landmarks`` does, or for an object whose transform
    cannot be inverted."""
    from dataclasses import replace

    from .core.mesh_landmarks import find_landmarks

    m = np.array(obj.matrix_world, dtype=np.float64)
    if not abs(np.linalg.det(m[:3, :3])) > 1e-12:
        raise ValueError(f"the object's scale is zero along an axis (scale {tuple(obj.scale)})")
    rest = rest_positions(obj).astype(np.float64)
    colours, source = skin_colours(obj)
    found = find_landmarks(rest @ m[:3, :3].T + m[:3, 3], mesh_triangles(obj.data), colours)
    inv = np.linalg.inv(m)
    notes = tuple(f"{n} ({source})" if "read from the mesh's colour" in n else n for n in found.notes)
    return replace(found, landmarks={k: inv[:3, :3] @ v + inv[:3, 3] for k, v in found.landmarks.items()},
                   notes=notes)


def skin_colours(obj) -> tuple[np.ndarray | None, str]:
    """The skin's colour at each vertex, linear RGB (N, 3), and where it came from; (None, "") if the
    mesh shows none.

    From the material that most of the mesh's faces use: the first image texture (sampled at the
    vertices' UVs, averaged over each vertex's corners) or colour attribute found upstream of its
    shader's Base Color; else the mesh's active colour attribute."""
    me = obj.data
    mats = [s.material for s in obj.material_slots]
    if mats and len(me.polygons):
        idx = np.empty(len(me.polygons), dtype=np.int64)
        me.polygons.foreach_get("material_index", idx)
        mat = mats[int(np.bincount(idx, minlength=len(mats)).argmax()) % len(mats)]
        found = _base_colour_source(mat) if mat is not None else None
        if found is not None:
            kind, what, uv_name = found
            if kind == "image":
                col = _image_at_vertices(me, what, uv_name)
                if col is not None:
                    return col, f"the texture '{what.name}'"
            else:
                attr = me.color_attributes.get(what) if what else me.color_attributes.active_color
                if attr is not None:
                    return _attribute_at_vertices(me, attr), f"the colour attribute '{attr.name}'"
    attr = me.color_attributes.active_color
    if attr is not None:
        return _attribute_at_vertices(me, attr), f"the colour attribute '{attr.name}'"
    return None, ""


def _base_colour_source(mat):
    """("image", image, uv map name or "") or ("attribute", name or "", "") upstream of the material's
    Base Color (or a shader's Color), or None."""
    nt = mat.node_tree if getattr(mat, "node_tree", None) is not None else None
    if nt is None:
        return None
    starts = [sock for node in nt.nodes if node.type in ("BSDF_PRINCIPLED", "BSDF_DIFFUSE", "EMISSION")
              for sock in node.inputs if sock.name in ("Base Color", "Color") and sock.is_linked]
    seen, queue = set(), [link.from_node for sock in starts for link in sock.links]
    while queue:
        node = queue.pop(0)
        if node.name in seen:
            continue
        seen.add(node.name)
        if node.type == "TEX_IMAGE" and node.image is not None:
            uv = ""
            vec = node.inputs.get("Vector")
            if vec is not None and vec.is_linked and vec.links[0].from_node.type == "UVMAP":
                uv = vec.links[0].from_node.uv_map
            return "image", node.image, uv
        if node.type == "VERTEX_COLOR":
            return "attribute", node.layer_name, ""
        if node.type == "ATTRIBUTE" and node.attribute_type == "GEOMETRY":
            return "attribute", node.attribute_name, ""
        queue += [link.from_node for sock in node.inputs if sock.is_linked for link in sock.links]
    return None


def _attribute_at_vertices(me, attr) -> np.ndarray:
    """A colour attribute as linear RGB per vertex (a corner attribute averaged over each vertex's corners)."""
    col = np.empty(len(attr.data) * 4, dtype=np.float32)
    attr.data.foreach_get("color", col)
    col = col.reshape(-1, 4)[:, :3].astype(np.float64)
    if attr.domain == "POINT":
        return col
    vi = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", vi)
    return _per_vertex(len(me.vertices), vi, col)


def _per_vertex(n: int, vertex_of: np.ndarray, values: np.ndarray) -> np.ndarray:
    count = np.bincount(vertex_of, minlength=n).astype(np.float64)
    out = np.stack([np.bincount(vertex_of, values[:, c], minlength=n) for c in range(values.shape[1])], axis=1)
    return out / np.maximum(count, 1)[:, None]


def _image_at_vertices(me, image, uv_name: str) -> np.ndarray | None:
    """The image (repeated) sampled at each corner's UV, linear RGB averaged per vertex; None without UVs
    or pixels."""
    uv_layer = me.uv_layers.get(uv_name) if uv_name else None
    if uv_layer is None:
        uv_layer = next((u for u in me.uv_layers if u.active_render), None) or me.uv_layers.active
    w, h = image.size
    if uv_layer is None or not (w and h) or len(me.loops) == 0:
        return None
    px = np.empty(w * h * image.channels, dtype=np.float32)
    image.pixels.foreach_get(px)
    px = px.reshape(h, w, image.channels)[..., :3].astype(np.float64)
    if image.colorspace_settings.name.lower().startswith("srgb") and not image.is_float:
        px = np.where(px <= 0.04045, px / 12.92, ((px + 0.055) / 1.055) ** 2.4)
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    uv_layer.uv.foreach_get("vector", uv)
    uv = uv.reshape(-1, 2).astype(np.float64)
    x = np.clip(np.floor((uv[:, 0] % 1.0) * w).astype(np.int64), 0, w - 1)
    y = np.clip(np.floor((uv[:, 1] % 1.0) * h).astype(np.int64), 0, h - 1)      # row 0 is the bottom
    vi = np.empty(len(me.loops), dtype=np.int64)
    me.loops.foreach_get("vertex_index", vi)
    return _per_vertex(len(me.vertices), vi, px[y, x])


def mesh_triangles(me) -> np.ndarray:
    """The mesh's polygons as triangles (T, 3)."""
    me.calc_loop_triangles()
    t = np.empty(len(me.loop_triangles) * 3, dtype=np.int64)
    me.loop_triangles.foreach_get("vertices", t)
    return t.reshape(-1, 3)


def mesh_edges(me) -> np.ndarray:
    e = np.empty(len(me.edges) * 2, dtype=np.int64)
    me.edges.foreach_get("vertices", e)
    return e.reshape(-1, 2)


def exclude_info(obj) -> tuple[np.ndarray | None, str]:
    """Vertices no muscle moves, and what to tell the user about them.

    The vertex group "FaceDrive exclude" (teeth, tongue, eyeballs) where the mesh has one; else its
    loose parts inside the head, with a note saying how many ("" where nothing is left out by itself).
    """
    vg = obj.vertex_groups.get(EXCLUDE_GROUP)
    if vg is None:
        mask, parts = loose_parts_inside(rest_positions(obj), mesh_edges(obj.data))
        if not parts:
            return None, ""
        return mask, (f"{parts} loose part(s) inside the head ({int(mask.sum())} vertices: eyes, teeth …) left "
                      f"out of the muscles; a vertex group '{EXCLUDE_GROUP}' chooses instead")
    return group_weights(obj, vg) > 0.0, ""


def jaw_group_weights(obj) -> np.ndarray | None:
    """The weights of the vertex group "FaceDrive jaw" (N,), NaN outside it; None without the group."""
    vg = obj.vertex_groups.get(JAW_GROUP)
    return None if vg is None else group_weights(obj, vg, outside=np.nan)


def group_weights(obj, vg, outside: float = 0.0) -> np.ndarray:
    """Each vertex's weight in the vertex group ``vg`` (N,), ``outside`` for vertices not in it."""
    out = np.full(len(obj.data.vertices), outside)
    gi = vg.index
    for v in obj.data.vertices:
        for g in v.groups:
            if g.group == gi:
                out[v.index] = g.weight
    return out


def _gain_ok(g: float) -> bool:
    return bool(np.isfinite(g)) and 0.0 <= g


def _cache_key(obj, lm=None):
    """What the cached driver depends on. Read in bulk from the stored landmarks each frame (they are
    checked only when the driver is rebuilt); anything unreadable gives a key no cache entry has."""
    me = obj.data
    raw = obj.get(LANDMARKS_PROP) if lm is None else lm
    try:
        marks = raw.to_dict() if hasattr(raw, "to_dict") else dict(raw)   # a fresh copy, compared by value
    except (TypeError, ValueError, AttributeError):
        marks = None
    return (obj.as_pointer(), me.as_pointer(), len(me.vertices), marks, int(obj.facedrive.rig_version))


def _jaw_settings(obj):
    s = obj.facedrive
    return float(s.jaw_alpha), s.jaw_mode, float(s.omega)


def build_driver(obj, landmarks: dict, exclude=None, version: int | None = None) -> FaceDriver:
    """A driver for ``obj`` with these landmarks (nothing written, nothing cached): the plan of a rig.

    ``exclude``: the mask of :func:`exclude_info`, where the caller has it already. ``version``: the rig
    definition's (:mod:`.core.rig_versions`); default the one the object was set up with."""
    from .core.rig_versions import definition_of

    rest = rest_positions(obj)
    if exclude is None:
        exclude = exclude_info(obj)[0]
    try:
        definition = definition_of(int(obj.facedrive.rig_version) if version is None else version)
        rig = build_rig(rest, check_landmarks(landmarks), definition, exclude=exclude, edges=mesh_edges(obj.data),
                        jaw=jaw_group_weights(obj))
        return FaceDriver(rest, rig)
    except ValueError as exc:
        raise RigError(f"the rig of '{obj.name}' cannot be built: {exc}") from None


def adopt_driver(obj, drv: FaceDriver) -> None:
    """Cache a driver built by :func:`build_driver` for the landmarks now stored on ``obj``."""
    landmarks_of(obj)
    _cache[obj.as_pointer()] = (_cache_key(obj), drv, rest_positions(obj))


def driver_for(obj) -> FaceDriver:
    """The cached driver of a rigged object, rebuilt when the mesh or the landmarks changed."""
    key = _cache_key(obj)
    entry = _cache.get(obj.as_pointer())
    if entry is None or entry[0] != key or key[3] is None:
        drv = build_driver(obj, landmarks_of(obj))
        entry = (key, drv, rest_positions(obj))
        _cache[obj.as_pointer()] = entry
    drv = entry[1]
    drv.set_jaw(*_jaw_settings(obj))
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
    """Make ``obj.facedrive.gains`` list the rig's muscles (keeping gains the user set; a muscle new to
    the list starts at the rig's default gain, 0 for one that is off until the animator dials it in)."""
    drv = driver_for(obj)
    names = drv.rig.muscle_names
    gains = obj.facedrive.gains
    have = {g.name: g.gain for g in gains}
    gains.clear()
    for n, default in zip(names, drv.rig.default_gains()):
        g = gains.add()
        g.name = n
        g.gain = have.get(n, float(default))


def gains_of(obj, drv: FaceDriver) -> np.ndarray:
    """Per-muscle gains (M,) from the object's settings; :class:`RigError` names a gain that is not a
    number ≥ 0 (a NaN typed in a script), and gains above the slider's range are held at its top."""
    from .props import GAIN_MAX

    items = obj.facedrive.gains
    names = tuple(items.keys())                             # bulk reads: this runs every frame
    values = np.empty(len(names), np.float32)
    items.foreach_get("gain", values)
    if names == drv.rig.muscle_names:                       # as sync_gains lists them
        g = values.astype(np.float64)
    else:
        g = drv.rig.default_gains()
        index = {m: i for i, m in enumerate(drv.rig.muscle_names)}
        for m, v in zip(names, values):
            if m in index:
                g[index[m]] = v
    if not np.all(np.isfinite(g) & (g >= 0)):
        bad = [m for m, v in zip(drv.rig.muscle_names, g) if not _gain_ok(v)]
        raise RigError(f"the gain of {', '.join(bad)} on '{obj.name}' is not a number ≥ 0: set it in the "
                       "FaceDrive ▸ Muscles panel")
    return np.minimum(g, GAIN_MAX)


def drive_key(obj):
    """The shape key FaceDrive writes on this object (followed through a rename), or None."""
    owned.adopt_legacy(obj)
    name = obj.facedrive.drive_key
    return owned.owned_key(obj, name) if name else None


def ensure_drive_key(obj):
    """The dedicated shape key the handler writes (value 1, relative to the Basis); made if missing.

    A key the user named "FaceDrive" is theirs: ours is then "FaceDrive.001".
    """
    me = obj.data
    if me.shape_keys is None:
        owned.add_shape_key(obj, "Basis")
    kb = drive_key(obj)
    if kb is None:
        kb = owned.add_shape_key(obj, DRIVE_KEY)
        obj.facedrive.drive_key = kb.name
    kb.value = 1.0
    kb.slider_max = 1.0
    kb.relative_key = me.shape_keys.reference_key
    owned.remember_key_names(obj)
    return kb


def remove_owned_keys(obj) -> None:
    """Remove every shape key FaceDrive made (the drive key, baked keys, a Basis FaceDrive added
    while no key of the user's needs it)."""
    keys = obj.data.shape_keys
    if keys is None:
        return
    drive_key(obj)                                   # follow a rename first
    mine = set(owned.names(obj, owned.SHAPE_KEY))
    ref = keys.reference_key
    for kb in [kb for kb in keys.key_blocks if kb.name in mine and kb != ref]:
        obj.shape_key_remove(kb)
    keys = obj.data.shape_keys
    if keys is not None and len(keys.key_blocks) == 1 and keys.key_blocks[0].name in mine:
        obj.shape_key_remove(keys.key_blocks[0])
    owned.disown(obj, owned.SHAPE_KEY)
    obj.facedrive.drive_key = ""
    owned.remember_key_names(obj)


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
           "exclude_info", "jaw_group_weights", "build_driver", "adopt_driver", "driver_for", "forget", "sync_gains", "gains_of", "drive_key",
           "ensure_drive_key", "remove_owned_keys", "write_key",
           "DRIVE_KEY", "LANDMARKS_PROP", "EXCLUDE_GROUP", "LANDMARK_IDS", "landmark_label"]
