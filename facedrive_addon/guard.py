"""All or nothing: a step's writes are undone if any of them fails.

Every step computes and checks everything it can before its first write (the "plan"); what can
still fail while writing (Blender refusing a value, a bug) must not leave a half-changed file. A
:class:`FileGuard` takes note of everything a FaceDrive step may change (the face object's custom
properties, FaceDrive settings, shape keys and animation data, the NLA tracks of its Head Rig (the
armature its head motion may go onto), the scene's frame range, frame rate,
current frame and clip, the clip's point tracks, and which actions, clips and objects exist) and
:meth:`FileGuard.restore` puts all of it back. Blender's own undo cannot serve here: it is off in
background (batch) runs, and an operator cannot undo its own half.
"""
from __future__ import annotations

import sys
from contextlib import contextmanager

import numpy as np

from .errors import FaceDriveError


def _copy(v):
    if hasattr(v, "to_dict"):
        return v.to_dict()
    if hasattr(v, "to_list"):
        return v.to_list()
    return v


def _rna_fields(group) -> dict:
    """A property group's values (collections as lists of dicts, ID pointers as the IDs)."""
    import bpy

    out = {}
    for p in group.bl_rna.properties:
        k = p.identifier
        if k == "rna_type":
            continue
        v = getattr(group, k)
        if p.type == "COLLECTION":
            out[k] = [_rna_fields(item) for item in v]
        elif p.type == "POINTER":
            out[k] = v if v is None or isinstance(v, bpy.types.ID) else _rna_fields(v)
        elif getattr(p, "is_array", False):
            out[k] = tuple(v)
        else:
            out[k] = v
    return out


def _set_rna_fields(group, fields: dict) -> None:
    for k, v in fields.items():
        p = group.bl_rna.properties.get(k)
        if p is None:
            continue
        if p.type == "COLLECTION":
            coll = getattr(group, k)
            coll.clear()
            for item_fields in v:
                _set_rna_fields(coll.add(), item_fields)
        elif isinstance(v, dict):
            _set_rna_fields(getattr(group, k), v)
        elif not p.is_readonly:
            cur = getattr(group, k)
            if (tuple(cur) if getattr(p, "is_array", False) else cur) != v:
                setattr(group, k, v)


class FileGuard:
    """What a step may change on ``obj``, ``scene`` and ``clip``, as it was when made."""

    def __init__(self, obj, scene, clip=None):
        import bpy

        self.bpy = bpy
        self.obj, self.scene, self.clip = obj, scene, clip
        self.ids = {name: {i.as_pointer() for i in getattr(bpy.data, name)}
                    for name in ("actions", "movieclips", "objects")}
        s = scene
        self.scene_state = (s.frame_start, s.frame_end, s.frame_current, s.render.fps, s.render.fps_base,
                            s.active_clip)
        self.scene_settings = _rna_fields(s.facedrive)
        self.obj_state = None
        self.rig_state = None
        if obj is not None and obj.type == "MESH":
            self.obj_state = self._object(obj)
            rig = obj.facedrive.head_rig                # the armature the head's motion may go onto
            if rig is not None:
                ad = rig.animation_data
                self.rig_state = (rig, ad is not None, [t.as_pointer() for t in ad.nla_tracks] if ad else [])
        self.clip_state = self._clip(clip) if clip is not None else None

    # ---- taking note ----------------------------------------------------------------------
    def _object(self, obj):
        props = {k: _copy(obj[k]) for k in obj.keys() if k != "facedrive"}
        keys = obj.data.shape_keys
        key_state = None
        if keys is not None:
            kad = keys.animation_data
            key_state = ([(kb.as_pointer(), kb.name, kb.value, kb.mute) for kb in keys.key_blocks],
                         kad is not None, kad.action if kad is not None else None,
                         {fc.data_path for fc in kad.drivers} if kad is not None else set())
        ad = obj.animation_data
        ad_state = None
        if ad is not None:
            ad_state = (ad.action, ad.action_blend_type, [t.as_pointer() for t in ad.nla_tracks],
                        getattr(ad, "action_slot", None))
        return props, _rna_fields(obj.facedrive), key_state, ad_state, obj.matrix_basis.copy()

    def _clip(self, clip):
        tracks = {}
        for t in clip.tracking.tracks:
            n = len(t.markers)
            frames = np.empty(n, np.int32)
            co = np.empty(2 * n, np.float32)
            mute = np.empty(n, bool)
            keyed = np.empty(n, bool)
            t.markers.foreach_get("frame", frames)
            t.markers.foreach_get("co", co)
            t.markers.foreach_get("mute", mute)
            t.markers.foreach_get("is_keyed", keyed)
            tracks[t.as_pointer()] = (frames, co.reshape(-1, 2), mute, keyed)
        return tracks

    # ---- putting back ---------------------------------------------------------------------
    def restore(self) -> None:
        """Put everything back as it was (each part on its own: one failure does not stop the rest)."""
        for part in (self._restore_scene, self._restore_object, self._restore_rig, self._restore_clip,
                     self._remove_new_ids):
            try:
                part()
            except Exception as exc:                   # keep going: the rest must still be put back
                print(f"FaceDrive: could not fully restore ({part.__name__}): {exc}", file=sys.stderr)
        from . import handler, rig_io

        rig_io.forget()
        handler.forget_buffers()

    def _restore_scene(self):
        s = self.scene
        start, end, current, fps, base, clip = self.scene_state
        s.render.fps, s.render.fps_base = fps, base
        s.frame_start, s.frame_end = start, end
        if s.active_clip != clip:
            s.active_clip = clip
        _set_rna_fields(s.facedrive, self.scene_settings)
        if s.frame_current != current:
            s.frame_current = current

    def _restore_object(self):
        if self.obj_state is None:
            return
        obj = self.obj
        props, settings, key_state, ad_state, basis = self.obj_state
        obj.facedrive.driving = False                  # no handler run on a half-restored object
        for k in [k for k in obj.keys() if k != "facedrive" and k not in props]:
            del obj[k]
        for k, v in props.items():
            obj[k] = v
        keys = obj.data.shape_keys
        if key_state is None:
            if keys is not None:
                obj.shape_key_clear()
        elif keys is not None:
            blocks, had_ad, action, drivers = key_state
            before = {p: (n, v, m) for p, n, v, m in blocks}
            kad = keys.animation_data
            if kad is not None:                        # drivers a step added on the keys' values
                for fc in [fc for fc in kad.drivers if fc.data_path not in drivers]:
                    kad.drivers.remove(fc)
            for kb in [kb for kb in keys.key_blocks if kb.as_pointer() not in before]:
                obj.shape_key_remove(kb)
            keys = obj.data.shape_keys
            if keys is not None:
                for kb in keys.key_blocks:
                    n, v, m = before[kb.as_pointer()]
                    if kb.name != n:
                        kb.name = n
                    kb.value, kb.mute = v, m
                if not had_ad and keys.animation_data is not None:
                    keys.animation_data_clear()
                elif had_ad and keys.animation_data is not None and keys.animation_data.action != action:
                    keys.animation_data.action = action
        ad = obj.animation_data
        if ad_state is None:
            if ad is not None:
                obj.animation_data_clear()
        elif ad is not None:
            action, blend, tracks, slot = ad_state
            for t in [t for t in ad.nla_tracks if t.as_pointer() not in tracks]:
                ad.nla_tracks.remove(t)
            if ad.action != action:
                ad.action = action
            if slot is not None and getattr(ad, "action_slot", None) != slot:
                ad.action_slot = slot
            ad.action_blend_type = blend
        _set_rna_fields(obj.facedrive, settings)
        obj.matrix_basis = basis                       # the head's pose, where it was written

    def _restore_rig(self):
        if self.rig_state is None:
            return
        rig, had_ad, tracks = self.rig_state
        ad = rig.animation_data
        if ad is None:
            return
        if not had_ad:
            rig.animation_data_clear()
            return
        for t in [t for t in ad.nla_tracks if t.as_pointer() not in tracks]:
            ad.nla_tracks.remove(t)

    def _restore_clip(self):
        if self.clip_state is None or self.clip.as_pointer() not in self.ids["movieclips"]:
            return
        tracks = self.clip.tracking.tracks
        new = [t for t in tracks if t.as_pointer() not in self.clip_state]
        if new:
            _delete_tracks(self.bpy, self.clip, new)
        for t in tracks:
            if t.as_pointer() not in self.clip_state:
                continue
            frames, co, mute, keyed = self.clip_state[t.as_pointer()]
            n = len(t.markers)
            now = np.empty(n, np.int32)
            t.markers.foreach_get("frame", now)
            keep = set(int(f) for f in frames)
            for f in now:
                if int(f) not in keep:
                    t.markers.delete_frame(int(f))
            for f, c, m, k in zip(frames, co, mute, keyed):
                mk = t.markers.find_frame(int(f), exact=True)
                if mk is None:
                    mk = t.markers.insert_frame(int(f), co=(float(c[0]), float(c[1])))
                mk.co = (float(c[0]), float(c[1]))
                mk.mute, mk.is_keyed = bool(m), bool(k)

    def _remove_new_ids(self):
        data = self.bpy.data
        for name in ("objects", "actions", "movieclips"):
            coll = getattr(data, name)
            for i in [i for i in coll if i.as_pointer() not in self.ids[name]]:
                coll.remove(i)


def _delete_tracks(bpy, clip, tracks) -> None:
    """Delete tracks (the API has no remove: Blender's own Delete Track, in a Clip Editor of a window)."""
    wm = bpy.context.window_manager
    window = wm.windows[0] if wm is not None and len(wm.windows) else None
    if window is None:
        raise RuntimeError(f"{len(tracks)} new track(s) of '{clip.name}' could not be deleted (no window)")
    area = window.screen.areas[0]
    old_type = area.type
    old_clip = None
    try:
        area.type = "CLIP_EDITOR"
        space = area.spaces.active
        old_clip = space.clip
        space.clip = clip
        doomed = {t.as_pointer() for t in tracks}
        selected = {t.as_pointer(): t.select for t in clip.tracking.tracks}
        for t in clip.tracking.tracks:
            t.select = t.as_pointer() in doomed
        region = next(r for r in area.regions if r.type == "WINDOW")
        with bpy.context.temp_override(window=window, area=area, region=region, space_data=space,
                                       edit_movieclip=clip):
            bpy.ops.clip.delete_track(confirm=False)
        for t in clip.tracking.tracks:
            t.select = selected.get(t.as_pointer(), False)
    finally:
        if area.type == "CLIP_EDITOR":
            area.spaces.active.clip = old_clip
        area.type = old_type


@contextmanager
def all_or_nothing(obj, scene, clip=None, what: str = "FaceDrive"):
    """Run the block's writes; on any exception put the file back as it was and raise a
    :class:`FaceDriveError` with one sentence saying so."""
    guard = FileGuard(obj, scene, clip)
    try:
        yield guard
    except FaceDriveError as exc:
        guard.restore()
        raise FaceDriveError(f"{exc}; the file is as it was before") from None
    except Exception as exc:
        guard.restore()
        print(f"FaceDrive: {what} failed: {exc.__class__.__name__}: {exc}", file=sys.stderr)
        raise FaceDriveError(f"{what} could not finish ({exc.__class__.__name__}: {exc}); the file is as it "
                             "was before") from exc
