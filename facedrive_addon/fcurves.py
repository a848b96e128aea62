"""The five curves as F-curves on custom properties, in an NLA track under the animator's action.

Layout on the face object (SPEC §6–7):

- custom properties ``fd_mouth``, ``fd_eye_l``, ``fd_eye_r``, ``fd_face``, ``fd_brow`` (0 … 1), and the
  extra channels' ``fd_smile_l`` … ``fd_brow_outer_r`` (:mod:`.core.channels`; they drive ARKit shape
  keys, not the muscles);
- an action "FaceDrive fit: <object>" holding one key per frame of each fitted curve, plus the raw
  normalised samples on ``fd_mouth_raw`` … (shown beside the fit in the Graph Editor; they drive
  nothing) and, for the curve-driven jaw mode, the crank angle ``fd_crank``;
- that action as a strip in the NLA track "FaceDrive fit" (the active action is evaluated on top
  of the whole NLA stack);
- the object's active action (the animator's) blends with ADD: a key there is an offset added to
  the fit. Blender stores a key inserted over the NLA (``keyframe_insert``, I over a property, the
  Graph Editor's Insert Keyframe) as the offset that gives the value shown, so the animator's way
  works as it does on any property: key the curve as it is on both sides of the frames to change
  (an offset of 0), then set the value wanted between and key it (an offset that gives exactly that).

What is made is recorded as FaceDrive's (:mod:`.owned`): the action by pointer (the NLA track is the
one whose strip holds it), the properties by name.

Works with Blender 4.4+'s layered actions (slots, channel bags) and with the older flat
``Action.fcurves`` of 4.2–4.3.
"""
from __future__ import annotations

import numpy as np

from . import owned
from .core.channels import ARKIT_OF, EXTRA_CHANNELS, EXTRA_PROPS
from .core.curves import CURVE_PROPS, CURVES

FIT_TRACK = "FaceDrive fit"
RAW_SUFFIX = "_raw"
_INTERP = {"CONSTANT": 0, "LINEAR": 1, "BEZIER": 2}


def _layered(action) -> bool:
    return hasattr(action, "layers") and hasattr(action, "slots")


def new_action(name: str, idblock):
    """A new action for ``idblock`` (an object, a shape-key block …) and the collection its F-curves go into."""
    import bpy

    act = bpy.data.actions.new(name)
    act.use_fake_user = False
    if _layered(act):
        slot = act.slots.new(id_type=idblock.id_type, name=idblock.name)
        layer = act.layers.new("FaceDrive")
        strip = layer.strips.new(type="KEYFRAME")
        return act, strip.channelbag(slot, ensure=True).fcurves
    return act, act.fcurves


def key_values_action(obj, name: str, frames, values: dict):
    """A new action on the object's shape keys keying each named key's value per frame (``values``:
    {key name: (F,) values}), assigned to the shape-key block (its animation data made, and recorded as
    FaceDrive's, where it had none). Returns the action."""
    key = obj.data.shape_keys
    act, fcs = new_action(name, key)
    for k, v in values.items():
        keyed_curve(fcs, f'key_blocks["{k}"].value', frames, v, "LINEAR")
    if key.animation_data is None:
        owned.own(obj, owned.KEY_ANIM_DATA)
    ad = key.animation_data_create()
    ad.action = act
    if hasattr(ad, "action_slot") and hasattr(act, "slots") and len(act.slots):
        ad.action_slot = act.slots[0]
    return act


def action_fcurves(action):
    """All F-curves of an action (every slot's), for reading."""
    if _layered(action):
        out = []
        for layer in action.layers:
            for strip in layer.strips:
                for bag in strip.channelbags:
                    out.extend(bag.fcurves)
        return out
    return list(action.fcurves)


def keyed_curve(fcurves, data_path: str, frames, values, interpolation: str = "LINEAR", group: str | None = None,
                index: int = 0):
    """One F-curve with a key per frame, written in bulk."""
    if not group:
        fc = fcurves.new(data_path, index=index)
    elif "group_name" in [p.identifier for p in fcurves.bl_rna.functions["new"].parameters]:   # 4.4+
        fc = fcurves.new(data_path, index=index, group_name=group)
    else:
        fc = fcurves.new(data_path, index=index, action_group=group)
    n = len(frames)
    fc.keyframe_points.add(n)
    co = np.empty((n, 2), dtype=np.float32)
    co[:, 0] = frames
    co[:, 1] = values
    fc.keyframe_points.foreach_set("co", co.ravel())
    fc.keyframe_points.foreach_set("interpolation", np.full(n, _INTERP[interpolation], dtype=np.int32))
    fc.update()
    return fc


def ensure_curve_props(obj, extras: bool = True) -> None:
    """The five curve properties (and the extra channels'), 0 … 1, with tooltips (values kept if already
    there)."""
    tips = [(p, f"FaceDrive curve {n}: 0 neutral … 1 the full expression (on the paper's "
                                   "scale, the clip's extreme)") for n, p in zip(CURVES, CURVE_PROPS)]
    if extras:
        tips += [(p, f"FaceDrive channel {n}: the weight of ARKit's {ARKIT_OF[n]} (0 … 1)")
                 for n, p in zip(EXTRA_CHANNELS, EXTRA_PROPS)]
    for prop, tip in tips:
        if prop not in obj.keys():
            owned.set_prop(obj, prop, 0.0)
        ui = obj.id_properties_ui(prop)
        ui.update(min=0.0, max=1.0, soft_min=0.0, soft_max=1.0, description=tip)


def has_extras(obj) -> bool:
    """Whether the object's fit has the extra channels (a fit made before them has the five alone)."""
    act = fit_action(obj)
    return act is not None and any(fc.data_path == f'["{EXTRA_PROPS[0]}"]' for fc in action_fcurves(act))


def write_fit(obj, frames, fitted, raw, crank=None, transforms=None, extra_fitted=None, extra_raw=None) -> object:
    """Replace the object's FaceDrive fit by these curves.

    Parameters
    ----------
    obj : bpy.types.Object
    frames : (F,) float
        Scene frames of the samples.
    fitted, raw : (F, 5) float
        Fitted and raw normalised curves.
    crank : (F,) float, optional
        Crank angle per frame (curve-driven jaw mode).
    transforms : (F, 4, 4) float, optional
        The object's ``matrix_basis`` per frame (the head's motion): written as location and rotation
        curves in the object's rotation mode.
    extra_fitted, extra_raw : (F, 12) float, optional
        The extra channels (:mod:`.core.channels`), fitted and raw, on ``fd_smile_l`` … beside the five.

    Returns
    -------
    The new action.
    """
    remove_fit(obj)
    extras = extra_fitted is not None
    ensure_curve_props(obj, extras)
    f = np.asarray(frames, dtype=np.float64)
    act, fcurves = new_action(f"FaceDrive fit: {obj.name}", obj)
    columns = [(CURVE_PROPS, fitted, raw, "FaceDrive curves")]
    if extras:
        columns.append((EXTRA_PROPS, extra_fitted, extra_raw, "FaceDrive extra channels"))
    for props, fit_, raw_, group in columns:
        for k, prop in enumerate(props):
            keyed_curve(fcurves, f'["{prop}"]', f, fit_[:, k], "LINEAR", group=group)
            raw_prop = prop + RAW_SUFFIX
            owned.set_prop(obj, raw_prop, float(raw_[0, k]))
            keyed_curve(fcurves, f'["{raw_prop}"]', f, raw_[:, k], "CONSTANT", group="FaceDrive raw samples")
    if crank is not None:
        owned.set_prop(obj, "fd_crank", float(crank[0]))
        keyed_curve(fcurves, '["fd_crank"]', f, crank, "LINEAR", group="FaceDrive jaw")
    if transforms is not None:
        _keyed_transforms(obj, fcurves, f, transforms)
    if obj.animation_data is None:
        owned.own(obj, owned.ANIM_DATA)
    ad = _fit_track_of(obj, act, f[0])
    obj.facedrive.fit_action = act
    if (ad.action is None or _only_facedrive_channels(ad.action)) and ad.action_blend_type != "ADD":
        if not owned.names(obj, owned.BLEND_TYPE):
            owned.own(obj, owned.BLEND_TYPE, ad.action_blend_type)
        ad.action_blend_type = "ADD"
    owned.set_prop(obj, "fd_frame_start", float(f[0]))
    return act


def _fit_track_of(idblock, act, start: float):
    """A new locked NLA track "FaceDrive fit" on ``idblock`` holding ``act`` as one strip from frame
    ``start`` (held beyond its ends, replacing what lies below); returns the animation data."""
    ad = idblock.animation_data_create()
    track = ad.nla_tracks.new()
    track.name = FIT_TRACK
    strip = track.strips.new(FIT_TRACK, int(np.floor(start)), act)
    strip.extrapolation = "HOLD"
    strip.blend_type = "REPLACE"
    track.lock = True
    return ad


def write_bone_motion(obj, rig, bone: str, frames, bases) -> object:
    """Replace the head motion FaceDrive wrote on a bone for ``obj``: the pose bone ``bone`` of the armature
    ``rig`` gets location and rotation curves (its rotation mode) of ``bases`` (F, 4, 4), its matrix_basis
    per frame, in a new action as a strip of an NLA track "FaceDrive fit" on the armature. Recorded on the
    face object (``facedrive.head_action``, the bone and its own pose before), which Clear goes by.
    Returns the action."""
    remove_bone_motion(obj)
    f = np.asarray(frames, dtype=np.float64)
    pb = rig.pose.bones[bone]
    before = [float(x) for row in pb.matrix_basis for x in row]
    made = rig.animation_data is None
    act = None
    try:
        act, fcurves = new_action(f"FaceDrive head: {obj.name}", rig)
        _keyed_transforms(pb, fcurves, f, bases, f'pose.bones["{_quoted(bone)}"].', group=bone)
        _fit_track_of(rig, act, f[0])
    except Exception:
        import bpy

        if act is not None:
            bpy.data.actions.remove(act)
        if made and rig.animation_data is not None:
            rig.animation_data_clear()
        raise
    s = obj.facedrive
    s.head_action, s.head_anim_made = act, made
    s.head_written_rig, s.head_written_bone, s.head_bone_rest = rig, bone, before
    return act


def _quoted(name: str) -> str:
    return name.replace("\\", "\\\\").replace('"', '\\"')


def remove_bone_motion(obj) -> None:
    """Remove the head bone's motion FaceDrive wrote for ``obj`` (its track and action on the armature),
    put the bone's own pose back, and remove the armature's animation data where FaceDrive made it and
    nothing else is left in it."""
    import bpy
    from mathutils import Matrix

    s = obj.facedrive
    act, rig = s.head_action, s.head_written_rig
    if act is None and rig is None:
        return
    ad = None if rig is None else rig.animation_data
    if ad is not None and act is not None:
        for t in [t for t in ad.nla_tracks if any(st.action == act for st in t.strips)]:
            ad.nla_tracks.remove(t)
        if s.head_anim_made and ad.action is None and not len(ad.nla_tracks) and not len(ad.drivers):
            rig.animation_data_clear()
    if rig is not None and s.head_written_bone in rig.pose.bones:
        rig.pose.bones[s.head_written_bone].matrix_basis = Matrix(np.array(s.head_bone_rest).reshape(4, 4).tolist())
    s.head_action, s.head_written_rig = None, None
    s.head_written_bone, s.head_anim_made = "", False
    if act is not None and act.users == 0:
        bpy.data.actions.remove(act)


def _keyed_transforms(obj, fcurves, frames, transforms, prefix: str = "", group: str = "FaceDrive head") -> None:
    """Location and rotation curves (in the object's rotation mode; or a pose bone's, with the bone's data
    path ``prefix``) of a matrix_basis per frame."""
    from mathutils import Matrix

    loc, rot = [], []
    mode, prev_q, prev_e = obj.rotation_mode, None, None
    for m in transforms:
        t, q, _ = Matrix([list(r) for r in m]).decompose()
        if prev_q is not None and q.dot(prev_q) < 0:
            q.negate()                                   # the same rotation, no flip between frames
        prev_q = q
        loc.append(tuple(t))
        if mode == "QUATERNION":
            rot.append(tuple(q))
        elif mode == "AXIS_ANGLE":
            axis, angle = q.to_axis_angle()
            rot.append((angle, *axis))
        else:
            prev_e = q.to_euler(mode, prev_e) if prev_e is not None else q.to_euler(mode)
            rot.append(tuple(prev_e))
    path = {"QUATERNION": "rotation_quaternion", "AXIS_ANGLE": "rotation_axis_angle"}.get(mode, "rotation_euler")
    loc, rot = np.array(loc), np.array(rot)
    for i in range(3):
        keyed_curve(fcurves, prefix + "location", frames, loc[:, i], "LINEAR", group=group, index=i)
    for i in range(rot.shape[1]):
        keyed_curve(fcurves, prefix + path, frames, rot[:, i], "LINEAR", group=group, index=i)


def _only_facedrive_channels(action) -> bool:
    return all(fc.data_path.startswith('["fd_') for fc in action_fcurves(action))


def fit_track(obj):
    """The NLA track whose strip holds the object's fit action, or None (deleted, or never made).

    Reads only (the panel calls it while drawing, where nothing may be written)."""
    act = obj.facedrive.fit_action
    ad = obj.animation_data
    if act is None or ad is None:
        return None
    for t in ad.nla_tracks:
        if any(st.action == act for st in t.strips):
            return t
    return None


def fit_action(obj):
    """The FaceDrive fit action of an object while its NLA track is there, else None."""
    return obj.facedrive.fit_action if fit_track(obj) is not None else None


def remove_fit(obj) -> None:
    """Remove the fit track and its action (the properties go with Clear)."""
    import bpy

    ad = obj.animation_data
    track = fit_track(obj)
    act = obj.facedrive.fit_action
    if track is not None:
        ad.nla_tracks.remove(track)
    obj.facedrive.fit_action = None
    if act is not None and act.users == 0:
        bpy.data.actions.remove(act)


def fitted_series(obj, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Curve k of the fit action: its key frames and values (without overrides)."""
    act = fit_action(obj)
    if act is None:
        raise ValueError(f"'{obj.name}' has no FaceDrive fit")
    path = f'["{CURVE_PROPS[k]}"]'
    for fc in action_fcurves(act):
        if fc.data_path == path:
            co = np.empty(len(fc.keyframe_points) * 2, dtype=np.float32)
            fc.keyframe_points.foreach_get("co", co)
            co = co.reshape(-1, 2)
            return co[:, 0].astype(np.float64), co[:, 1].astype(np.float64)
    raise ValueError(f"the fit of '{obj.name}' has no curve {CURVE_PROPS[k]}")


def replace_crank(obj, frames, crank) -> None:
    """Write (or remove, with ``crank`` None) the fit action's crank-angle curve ``fd_crank``."""
    act = fit_action(obj)
    if act is None:
        return
    if _layered(act):
        bags = [b for layer in act.layers for s in layer.strips for b in s.channelbags]
        fcurves = bags[0].fcurves if bags else None
    else:
        fcurves = act.fcurves
    if fcurves is None:
        return
    old = next((fc for fc in fcurves if fc.data_path == '["fd_crank"]'), None)
    if old is not None:
        fcurves.remove(old)
    if crank is not None:
        obj["fd_crank"] = float(crank[0])
        keyed_curve(fcurves, '["fd_crank"]', frames, crank, "LINEAR", group="FaceDrive jaw")
