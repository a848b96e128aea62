"""The "Track & Drive" panel, in the 3D Viewport's sidebar and the Clip Editor's."""
from __future__ import annotations

import bpy

from ..facedrive_addon import clip_io, fcurves, keydrive, rig_io
from ..facedrive_addon.core.linkage import FRAME_LOCAL_MODES


def _state(layout, label, ok, detail=""):
    row = layout.row()
    row.label(text=f"{label}: {detail}" if detail else label, icon="CHECKMARK" if ok else "RADIOBUT_OFF")


def _chars(context) -> int:
    """About how many characters of label text fit across the panel's region."""
    region = getattr(context, "region", None)
    scale = context.preferences.system.ui_scale if getattr(context, "preferences", None) else 1.0
    width = region.width if region is not None else 300
    return max(16, int(width / (6.5 * scale)) - 6)


def _wrapped(layout, text: str, width: int = 48, icon="NONE"):
    """A long text as several labels, broken at words (a panel label cuts what does not fit)."""
    import textwrap

    for part in text.split("; "):
        for i, line in enumerate(textwrap.wrap(part, width) or [""]):
            layout.label(text=line, icon=icon if i == 0 else "BLANK1")


def _draw_key_map(layout, obj, by_keys):
    """What the curves drive: muscles or the mesh's ARKit shape keys, and the mapping to those keys."""
    col = layout.column(align=True)
    col.prop(obj.facedrive, "drive_target", text="Drive")
    if not by_keys:
        return
    keys = obj.data.shape_keys
    rows = obj.facedrive.key_map
    if not len(rows):
        default = keydrive.default_map(obj)
        col.label(text=f"Default mapping, {len(default)} rows (written by Track & Drive)", icon="INFO")
    for i, r in enumerate(rows):
        row = col.row(align=True)
        split = row.split(factor=0.3, align=True)       # the key's name gets the room
        split.prop(r, "curve", text="")
        rest = split.split(factor=0.72, align=True)
        if keys is not None:
            rest.prop_search(r, "key", keys, "key_blocks", text="", icon="NONE")
        else:
            rest.prop(r, "key", text="")
        rest.prop(r, "gain", text="")
        row.operator("facedrive.key_map_remove", text="", icon="X").index = i
    row = col.row(align=True)
    row.operator("facedrive.key_map_add", icon="ADD", text="Edit Mapping" if not len(rows) else "Add Row")
    row.operator("facedrive.key_map_extra", icon="SHAPEKEY_DATA", text="Use Extra Channels")


def draw_panel(layout, context):
    from ..operators.track import active_clip

    scene = context.scene
    s = scene.facedrive
    obj = rig_io.active_face(context)
    clip = active_clip(context)

    col = layout.column(align=True)
    col.prop(scene, "active_clip", text="Clip")
    if clip is not None and scene.active_clip is None:
        col.label(text=f"Using '{clip.name}' (open in the Clip Editor)", icon="CLIP")
    face_ok = obj is not None and obj.type == "MESH"
    col.label(text=f"Face: {obj.name}" if face_ok else "Face: select a mesh", icon="MESH_MONKEY" if face_ok else "ERROR")
    if clip is not None and clip.fps > 0:
        scene_fps = scene.render.fps / scene.render.fps_base
        if abs(clip.fps - scene_fps) > 1e-3 * clip.fps:
            note = "Track & Drive will match it" if s.match_clip_fps else "the face will not play at the video's speed"
            col.label(text=f"Clip {clip.fps:g} fps, scene {scene_fps:g} fps: {note}", icon="TIME")

    box = layout.box()
    tracks = clip_io.point_tracks(clip) if clip is not None else {}
    _state(box, "Tracked", len(tracks) == 15, f"{len(tracks)}/15 tracks" if clip is not None else "no clip")
    fitted = face_ok and fcurves.fit_action(obj) is not None
    _state(box, "Fitted", fitted, obj.facedrive.clip_name if fitted else "")
    by_keys = face_ok and keydrive.uses_keys(obj)
    if by_keys:
        n = len({r.key for r in obj.facedrive.key_map}) if obj.facedrive.keys_driven else 0
        _state(box, "Shape keys", obj.facedrive.keys_driven, f"{n} driven" if n else "")
    else:
        rigged = face_ok and rig_io.has_rig(obj)
        _state(box, "Rig", rigged, rig_io.rig_version_note(obj) if rigged else "")
    driving = face_ok and obj.facedrive.driving
    if not by_keys:
        _state(box, "Driving", driving)
    if face_ok and obj.facedrive.error:
        box.label(text=obj.facedrive.error, icon="ERROR")

    progress = context.window_manager.facedrive_progress
    if progress >= 0.0 and hasattr(layout, "progress"):                 # UILayout.progress: Blender 4.0+
        doing = context.window_manager.facedrive_doing or "tracking"          # or "looking for the face"
        layout.progress(factor=progress, type="BAR",
                        text=f"{doing[:1].upper() + doing[1:]} {100 * progress:.0f}% — Esc to cancel")
    else:
        row = layout.row()
        row.scale_y = 1.6
        row.operator("facedrive.track_and_drive", icon="TRACKING")

    if face_ok and (by_keys or keydrive.arkit_keys(obj)):
        _draw_key_map(layout, obj, by_keys)

    col = layout.column(align=True)
    row = col.row(align=True)
    row.prop(s, "neutral_mode", expand=True)
    if s.neutral_mode == "FRAME":
        col.prop(s, "neutral_offset")
    if fitted:
        row = col.row(align=True)
        row.label(text=f"Neutral used: frame {obj.facedrive.neutral_frame}", icon="USER")
        row.operator("facedrive.goto_neutral", text="", icon="TIME")
        row.operator("facedrive.set_neutral", text="", icon="PINNED")
    col.prop(s, "mirrored")
    col.prop(s, "head_model", text="Head")
    col.prop(s, "curve_scale", text="Scale")
    if s.curve_scale == "CLIP_MAX":
        col.prop(s, "stabilise")
    elif clip is not None:
        # The clip camera's lens: the calibrated curves take the head's pose out as it sees the face.
        row = col.row(align=True)
        row.prop(clip.tracking.camera, "focal_length", text="Lens")
        row.prop(clip.tracking.camera, "sensor_width", text="Sensor")
        if clip_io.clip_lens(clip) is None:
            _wrapped(col, "Lens not set (Blender's 24 mm): head turns are taken out as a distant camera sees "
                     "them", _chars(context), icon="INFO")
    col.prop(s, "head_motion")
    if s.head_motion and obj is not None and obj.type == "MESH":
        sub = col.column(align=True)
        sub.prop(obj.facedrive, "head_rig", text="Rig")
        if obj.facedrive.head_rig is not None and obj.facedrive.head_rig.type == "ARMATURE":
            sub.prop_search(obj.facedrive, "head_bone", obj.facedrive.head_rig.data, "bones", text="Bone")
    col.prop(s, "match_clip_fps")
    col.prop(s, "noise_floor")
    col.prop(s, "show_per_curve", icon="TRIA_DOWN" if s.show_per_curve else "TRIA_RIGHT", emboss=False)
    if s.show_per_curve:
        for i, name in enumerate(("Mouth", "Eye L", "Eye R", "Face", "Brow")):
            row = col.row(align=True)
            row.label(text=name)
            row.prop(s, "dead_zone", index=i, text="Dead")
            row.prop(s, "gain", index=i, text="Gain")
    col.prop(s, "max_lost")
    col.prop(s, "fit_mode")
    sub = col.row(align=True)
    sub.prop(s, "degree")
    if s.fit_mode in {"AUTO", "WINDOWED"}:
        sub.prop(s, "window")
    row = col.row(align=True)
    row.prop(s, "alpha")
    row.prop(s, "beta")
    row.prop(s, "gamma")
    if face_ok and not by_keys:
        col.prop(obj.facedrive, "jaw_mode")
        row = col.row(align=True)
        row.prop(obj.facedrive, "jaw_alpha")
        if obj.facedrive.jaw_mode not in FRAME_LOCAL_MODES:
            row.prop(obj.facedrive, "omega")

    col = layout.column(align=True)
    row = col.row(align=True)
    row.operator("facedrive.track_clip", icon="TRACKER")
    row.operator("facedrive.fit_curves", icon="GRAPH")
    row = col.row(align=True)
    row.operator("facedrive.add_landmarks", icon="EMPTY_AXIS")
    row.operator("facedrive.setup_rig", icon="MOD_ARMATURE")
    check = [c[rig_io.LANDMARK_EMPTY_PROP] for c in obj.children if c.get(rig_io.LANDMARK_CHECK_PROP)] \
        if face_ok else []
    if check:
        col.label(text=f"Check first (cubes): {', '.join(sorted(check))}", icon="ERROR")
    row = col.row(align=True)
    if driving:
        row.operator("facedrive.drive", text="Stop Driving", icon="PAUSE").enable = False
    else:
        row.operator("facedrive.drive", icon="PLAY").enable = True
    row.operator("facedrive.bake", icon="SHAPEKEY_DATA")
    col.operator("facedrive.bake_arkit", icon="SHAPEKEY_DATA")
    row = col.row(align=True)
    row.operator("facedrive.export_live_link", icon="EXPORT")
    row.operator("facedrive.import_live_link", icon="IMPORT")
    col.operator("facedrive.clear", icon="TRASH")
    if face_ok and obj.facedrive.status:
        st = obj.facedrive
        box = layout.box()
        warn = "(" in st.status
        _wrapped(box, st.status, _chars(context), icon="ERROR" if warn else "INFO")
        if st.details and st.details != st.status:
            box.prop(st, "show_details", text="Details", icon="TRIA_DOWN" if st.show_details else "TRIA_RIGHT",
                     emboss=False)
            if st.show_details:
                _wrapped(box.column(align=True), st.details, _chars(context))


class _TrackDrive:
    """The panel's body, shared by the 3D Viewport's sidebar and the Clip Editor's."""

    bl_label = "Track & Drive"
    bl_region_type = "UI"
    bl_category = "FaceDrive"

    def draw(self, context):
        draw_panel(self.layout, context)


class VIEW3D_PT_facedrive(_TrackDrive, bpy.types.Panel):
    bl_idname = "VIEW3D_PT_facedrive"
    bl_space_type = "VIEW_3D"


class VIEW3D_PT_facedrive_muscles(bpy.types.Panel):
    bl_label = "Muscles"
    bl_idname = "VIEW3D_PT_facedrive_muscles"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "FaceDrive"
    bl_parent_id = "VIEW3D_PT_facedrive"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        obj = rig_io.active_face(context)
        return obj is not None and obj.type == "MESH" and len(obj.facedrive.gains) > 0

    def draw(self, context):
        obj = rig_io.active_face(context)
        self.layout.prop(obj.facedrive, "show_muscles")
        col = self.layout.column(align=True)
        for g in obj.facedrive.gains:
            col.prop(g, "gain", text=g.name)


class CLIP_PT_facedrive(_TrackDrive, bpy.types.Panel):
    bl_idname = "CLIP_PT_facedrive"
    bl_space_type = "CLIP_EDITOR"
