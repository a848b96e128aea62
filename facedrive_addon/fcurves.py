"""The five curves as F-curves on custom properties, in an NLA track under the animator's action.

Layout on the face object (SPEC §6–7):

- custom properties ``fd_mouth``, ``fd_eye_l``, ``fd_eye_r``, ``fd_face``, ``fd_brow`` (0 … 1);
- an action "FaceDrive fit: <object>" holding one key per frame of each fitted curve, plus the raw
  normalised samples on ``fd_mouth_raw`` … (shown beside the fit in the Graph Editor; they drive
  nothing) and, for the curve-driven jaw mode, the crank angle ``fd_crank``;
- that action as a strip in the NLA track "FaceDrive fit" (the active action is evaluated on top
  of the whole NLA stack);
- the object's active action (the animator's) blends with ADD: a key there is an offset added to
  the fit; key 0 on both sides of an override and it changes only the frames between.

Works with Blender 4.4+'s layered actions (slots, channel bags) and with the older flat
``Action.fcurves`` of 4.2–4.3.
"""
from __future__ import annotations

import numpy as np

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


def keyed_curve(fcurves, data_path: str, frames, values, interpolation: str = "LINEAR", group: str | None = None):
    """One F-curve with a key per frame, written in bulk."""
    if not group:
        fc = fcurves.new(data_path)
    elif "group_name" in [p.identifier for p in fcurves.bl_rna.functions["new"].parameters]:   # 4.4+
        fc = fcurves.new(data_path, group_name=group)
    else:
        fc = fcurves.new(data_path, action_group=group)
    n = len(frames)
    fc.keyframe_points.add(n)
    co = np.empty((n, 2), dtype=np.float32)
    co[:, 0] = frames
    co[:, 1] = values
    fc.keyframe_points.foreach_set("co", co.ravel())
    fc.keyframe_points.foreach_set("interpolation", np.full(n, _INTERP[interpolation], dtype=np.int32))
    fc.update()
    return fc


def ensure_curve_props(obj) -> None:
    """The five curve properties, 0 … 1, with tooltips (values kept if already there)."""
    for name, prop in zip(CURVES, CURVE_PROPS):
        if prop not in obj.keys():
            obj[prop] = 0.0
        ui = obj.id_properties_ui(prop)
        ui.update(min=0.0, max=1.0, soft_min=0.0, soft_max=1.0,
                  description=f"FaceDrive curve {name}: 0 neutral … 1 the clip's extreme")


def write_fit(obj, frames, fitted, raw, crank=None) -> object:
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

    Returns
    -------
    The new action.
    """
    remove_fit(obj)
    ensure_curve_props(obj)
    f = np.asarray(frames, dtype=np.float64)
    act, fcurves = new_action(f"FaceDrive fit: {obj.name}", obj)
    for k, prop in enumerate(CURVE_PROPS):
        keyed_curve(fcurves, f'["{prop}"]', f, fitted[:, k], "LINEAR", group="FaceDrive curves")
        raw_prop = prop + RAW_SUFFIX
        obj[raw_prop] = float(raw[0, k])
        keyed_curve(fcurves, f'["{raw_prop}"]', f, raw[:, k], "CONSTANT", group="FaceDrive raw samples")
    if crank is not None:
        obj["fd_crank"] = float(crank[0])
        keyed_curve(fcurves, '["fd_crank"]', f, crank, "LINEAR", group="FaceDrive jaw")
    ad = obj.animation_data_create()
    track = ad.nla_tracks.new()
    track.name = FIT_TRACK
    strip = track.strips.new(FIT_TRACK, int(np.floor(f[0])), act)
    strip.extrapolation = "HOLD"
    strip.blend_type = "REPLACE"
    track.lock = True
    if ad.action is None or _only_facedrive_channels(ad.action):
        ad.action_blend_type = "ADD"
    obj["fd_frame_start"] = float(f[0])
    return act


def _only_facedrive_channels(action) -> bool:
    return all(fc.data_path.startswith('["fd_') for fc in action_fcurves(action))


def fit_action(obj):
    """The FaceDrive fit action of an object, or None."""
    ad = obj.animation_data
    if ad is None:
        return None
    track = ad.nla_tracks.get(FIT_TRACK)
    if track is None or not track.strips:
        return None
    return track.strips[0].action


def remove_fit(obj) -> None:
    """Remove the fit track, its action and the properties FaceDrive made."""
    import bpy

    ad = obj.animation_data
    if ad is not None:
        track = ad.nla_tracks.get(FIT_TRACK)
        if track is not None:
            acts = [s.action for s in track.strips if s.action is not None]
            ad.nla_tracks.remove(track)
            for a in acts:
                if a.users == 0:
                    bpy.data.actions.remove(a)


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
