"""What FaceDrive made on a face object, recorded as it is made, so that Clear removes that and
nothing else.

Nothing is found by a name prefix: a user's shape key ``FD smile`` or property ``fd_notes`` is the
user's. Each write that creates something records it in ``object.facedrive.owned`` (saved in the
.blend): custom properties and shape keys by name, actions and objects by ID pointer (a rename keeps
them), the NLA track through the fit action its strip holds. The shape key FaceDrive drives is
followed through a rename: the names of the mesh's shape keys are remembered whenever FaceDrive
writes them, and a key of ours that has gone while exactly one new name has appeared is that key.

What came with a mesh stays with it: the sample head's stored landmarks are not recorded, so Clear
keeps them (Track & Drive then rigs it the same way again).

A file made by FaceDrive 0.1 (before these records) is adopted on first use with the exact names
0.1 made (:func:`adopt_legacy`).
"""
from __future__ import annotations

import json

PROP = "prop"
SHAPE_KEY = "shape_key"
OBJECT = "object"
BLEND_TYPE = "blend_type"        # the animation data's blend type before FaceDrive set it (name = that)
ANIM_DATA = "anim_data"          # FaceDrive created the object's animation data
KEY_ANIM_DATA = "key_anim_data"  # … and the shape-key block's
KEY_DRIVER = "key_driver"        # a driver on a shape key's value (name = the key's)
ARKIT_KEY = "arkit_key"          # a shape key baked as an ARKit shape (also a SHAPE_KEY; a muscle bake keeps it)
_KINDS = (PROP, SHAPE_KEY, OBJECT, BLEND_TYPE, ANIM_DATA, KEY_ANIM_DATA, KEY_DRIVER, ARKIT_KEY)


def _records(obj):
    return obj.facedrive.owned


def own(obj, kind: str, name: str = "", id_=None) -> None:
    """Record that FaceDrive made ``name`` (or the ID ``id_``) of this kind on ``obj``."""
    if kind not in _KINDS:
        raise ValueError(f"unknown kind of owned data {kind!r}")
    for r in _records(obj):
        if r.kind == kind and r.name == name and (id_ is None or r.id == id_):
            return
    r = _records(obj).add()
    r.kind, r.name = kind, name
    if id_ is not None:
        r.id = id_


def owns(obj, kind: str, name: str) -> bool:
    return any(r.kind == kind and r.name == name for r in _records(obj))


def names(obj, kind: str) -> list[str]:
    return [r.name for r in _records(obj) if r.kind == kind]


def ids(obj, kind: str) -> list:
    return [r.id for r in _records(obj) if r.kind == kind and r.id is not None]


def disown(obj, kind: str, name: str | None = None, id_=None) -> None:
    recs = _records(obj)
    for i in reversed(range(len(recs))):
        r = recs[i]
        if r.kind == kind and (name is None or r.name == name) and (id_ is None or r.id == id_):
            recs.remove(i)


def release_key_anim_data(obj) -> None:
    """Clear the shape-key block's animation data where FaceDrive made it and nothing is left in it (no
    action, driver or NLA track: a driver the user added since stays, and the data with it)."""
    keys = obj.data.shape_keys if obj.type == "MESH" else None
    if keys is None or not owns(obj, KEY_ANIM_DATA, ""):
        return
    ad = keys.animation_data
    if ad is None or (ad.action is None and not len(ad.drivers) and not len(ad.nla_tracks)):
        if ad is not None:
            keys.animation_data_clear()
        disown(obj, KEY_ANIM_DATA)


def set_prop(obj, name: str, value) -> None:
    """Set a custom property FaceDrive owns (recorded unless it was there before FaceDrive)."""
    if name not in obj.keys():
        own(obj, PROP, name)
    obj[name] = value


# ---- shape keys -----------------------------------------------------------------------------

def remember_key_names(obj) -> None:
    keys = obj.data.shape_keys
    now = [] if keys is None else [k.name for k in keys.key_blocks]
    text = json.dumps(now)
    if obj.facedrive.key_names != text:
        obj.facedrive.key_names = text


def owned_key(obj, name: str):
    """The shape key FaceDrive made under ``name``, followed through a rename; None if it is gone."""
    keys = obj.data.shape_keys
    if keys is None:
        return None
    kb = keys.key_blocks.get(name)
    if kb is not None:
        return kb
    try:
        before = json.loads(obj.facedrive.key_names or "[]")
    except ValueError:
        return None
    now = [k.name for k in keys.key_blocks]
    gone = [n for n in before if n not in now]
    new = [n for n in now if n not in before]
    if gone == [name] and len(new) == 1:
        renamed = new[0]
        for r in _records(obj):
            if r.kind == SHAPE_KEY and r.name == name:
                r.name = renamed
        if obj.facedrive.drive_key == name:
            obj.facedrive.drive_key = renamed
        remember_key_names(obj)
        return keys.key_blocks[renamed]
    return None


def add_shape_key(obj, name: str):
    """A new shape key that FaceDrive owns (Blender adds ``.001`` … where the name is taken)."""
    kb = obj.shape_key_add(name=name, from_mix=False)
    own(obj, SHAPE_KEY, kb.name)
    return kb


# ---- legacy files ---------------------------------------------------------------------------

_LEGACY_PROPS = ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow", "fd_mouth_raw", "fd_eye_l_raw",
                 "fd_eye_r_raw", "fd_face_raw", "fd_brow_raw", "fd_coefficients", "fd_fit", "fd_frame_start",
                 "fd_crank", "facedrive_created_basis")


def adopt_legacy(obj) -> None:
    """Records for an object driven by FaceDrive 0.1, which kept none: its exact names, no prefixes.

    The stored landmarks are left to the mesh (0.1 cannot tell the user's placement from a sample's).
    """
    if len(_records(obj)) or obj.facedrive.drive_key:
        return
    ad = obj.animation_data
    track = ad.nla_tracks.get("FaceDrive fit") if ad is not None else None
    keys = obj.data.shape_keys
    kb = keys.key_blocks.get("FaceDrive") if keys is not None else None
    if track is None or not track.strips or track.strips[0].action is None:
        return                        # no 0.1 fit: a key of the user's may be called "FaceDrive" too
    for p in _LEGACY_PROPS:
        if p in obj.keys():
            own(obj, PROP, p)
    obj.facedrive.fit_action = track.strips[0].action
    if kb is not None:
        own(obj, SHAPE_KEY, kb.name)
        obj.facedrive.drive_key = kb.name
        if obj.get("facedrive_created_basis") and keys.reference_key is not None:
            own(obj, SHAPE_KEY, keys.reference_key.name)
    if keys is not None:
        muscle_names = {g.name for g in obj.facedrive.gains}
        for k in keys.key_blocks:
            n = k.name
            if (n.startswith("FD muscle ") and n[len("FD muscle "):] in muscle_names) or _legacy_sample(n):
                own(obj, SHAPE_KEY, n)
        if keys.animation_data is not None and keys.animation_data.action is not None \
                and keys.animation_data.action.name.startswith("FaceDrive bake"):
            obj.facedrive.bake_action = keys.animation_data.action
    remember_key_names(obj)


def _legacy_sample(name: str) -> bool:
    """0.1's sampled bake keys: ``FD jaw NN`` and ``FD lid L NN`` / ``FD lid R NN``."""
    parts = name.split(" ")
    if len(parts) == 3 and parts[:2] == ["FD", "jaw"]:
        return parts[2].isdigit() and len(parts[2]) == 2
    if len(parts) == 4 and parts[:2] == ["FD", "lid"] and parts[2] in ("L", "R"):
        return parts[3].isdigit() and len(parts[3]) == 2
    return False
