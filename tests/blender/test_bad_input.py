"""Bad input and faults: one clear sentence, and the file exactly as it was.

Every case is a row of the README's table (``scripts/bad_input_table.py`` writes it from
:data:`CASES` and :data:`KEPT`; ``tests/core/test_readme_table.py`` fails when the README's copy is
stale). A *refusal* (:data:`CASES`) runs the action on a prepared file, expects the operator to
cancel with exactly the sentence in the table, and compares the whole file before and after
(:func:`file_state`: every object's properties, FaceDrive settings, shape keys and their data,
animation data, transform and vertices; every action, clip, track and marker; the scene's range,
rate, frame and clip). A *kept* row (:data:`KEPT`) is a test of its own below, for what FaceDrive
must handle rather than refuse (the user's own data, frames out of step, still faces …).

This module imports bpy only inside functions, so that the table can be read without Blender.
"""
from __future__ import annotations

import hashlib
import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import pytest

# ---- the table -------------------------------------------------------------------------------


@dataclass
class Case:
    id: str
    input: str               # what the user brought or did
    action: str              # the operator (or event) it meets
    sees: str                # the sentence, exactly ({tmp}: the test's folder)
    make: Callable = field(repr=False, default=None)     # (ctx) -> the action to run


CASES: list[Case] = []
KEPT: list[tuple[str, str, str]] = []          # (input, what the user sees, what stays as it was)


def refusal(input: str, action: str, sees: str):
    def deco(fn):
        CASES.append(Case(fn.__name__, input, action, sees, fn))
        return fn
    return deco


def kept(input: str, sees: str, stays: str):
    def deco(fn):
        KEPT.append((input, sees, stays))
        return fn
    return deco


# ---- helpers ---------------------------------------------------------------------------------

class Ctx:
    def __init__(self, bl, tmp: Path, shared: Path, monkeypatch=None):
        self.bl, self.tmp, self.shared, self.monkeypatch = bl, tmp, shared, monkeypatch
        self.grid = str(shared / "grid_corpus" / "bbaf2n.mpg")
        self.fgnet = shared / "fgnet_talking_face_dev" / "frames"

    def head(self):
        self.bl.ops.facedrive.add_sample_head()
        return self.bl.context.active_object

    def mesh(self, add="primitive_uv_sphere_add"):
        getattr(self.bl.ops.mesh, add)()
        return self.bl.context.active_object

    def driven(self):
        head = self.head()
        assert self.bl.ops.facedrive.track_and_drive(clip_path=self.grid) == {"FINISHED"}
        return head

    def avi(self, name, images, fps=25):
        import cv2

        images = list(images)
        h, w = images[0].shape[:2]
        path = self.tmp / name
        out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
        for img in images:
            out.write(img if img.ndim == 3 else cv2.cvtColor(img, cv2.COLOR_GRAY2BGR))
        out.release()
        return str(path)

    def grid_frames(self, n=75):
        import cv2

        cap = cv2.VideoCapture(self.grid)
        out = []
        while len(out) < n:
            ok, img = cap.read()
            if not ok:
                break
            out.append(img)
        return out

    def clip(self, path):
        clip = self.bl.data.movieclips.load(path)
        self.bl.context.scene.active_clip = clip
        return clip

    def track_and_drive(self, **kw):
        return lambda: self.bl.ops.facedrive.track_and_drive(**kw)


def _digest(a) -> str:
    return hashlib.sha1(np.ascontiguousarray(a).tobytes()).hexdigest()


def _props(idblock) -> dict:
    out = {}
    for k in idblock.keys():
        v = idblock[k]
        v = v.to_dict() if hasattr(v, "to_dict") else v.to_list() if hasattr(v, "to_list") else v
        out[k] = repr(v)
    return out


def _rna(group) -> dict:
    import bpy

    out = {}
    for p in group.bl_rna.properties:
        k = p.identifier
        if k == "rna_type":
            continue
        v = getattr(group, k)
        if p.type == "COLLECTION":
            out[k] = [_rna(i) for i in v]
        elif p.type == "POINTER":
            out[k] = v.name if isinstance(v, bpy.types.ID) else None if v is None else _rna(v)
        elif getattr(p, "is_array", False):
            out[k] = tuple(v)
        else:
            out[k] = "nan" if isinstance(v, float) and math.isnan(v) else v
    return out


def delete_track(bl, clip, name: str) -> None:
    """Delete a track as the Clip Editor's Delete Track does (the Python API has no remove)."""
    window = bl.context.window_manager.windows[0]
    area = window.screen.areas[0]
    area.type = "CLIP_EDITOR"
    area.spaces.active.clip = clip
    region = next(r for r in area.regions if r.type == "WINDOW")
    for t in clip.tracking.tracks:
        t.select = t.name == name
    with bl.context.temp_override(window=window, area=area, region=region, space_data=area.spaces.active,
                                  edit_movieclip=clip):
        assert bl.ops.clip.delete_track(confirm=False) == {"FINISHED"}


def file_state(bl) -> dict:
    """Everything FaceDrive could touch in the open file, comparable with ==."""
    state = {"actions": sorted((a.name, a.users) for a in bl.data.actions),
             "clips": {}, "objects": {}, "meshes": sorted(m.name for m in bl.data.meshes)}
    for c in bl.data.movieclips:
        tracks = {}
        for t in c.tracking.tracks:
            n = len(t.markers)
            fr, co = np.empty(n, np.int32), np.empty(2 * n, np.float32)
            mute, keyed = np.empty(n, bool), np.empty(n, bool)
            for name, arr in (("frame", fr), ("co", co), ("mute", mute), ("is_keyed", keyed)):
                t.markers.foreach_get(name, arr)
            tracks[t.name] = (_digest(fr), _digest(co), _digest(mute), _digest(keyed))
        state["clips"][c.name] = (c.filepath, c.frame_start, c.frame_offset, tracks)
    for o in bl.data.objects:
        s = {"props": _props(o), "matrix": repr([list(r) for r in o.matrix_world]), "parent": o.parent and o.parent.name}
        if getattr(o, "facedrive", None) is not None:
            s["facedrive"] = _rna(o.facedrive)
        ad = o.animation_data
        s["anim"] = None if ad is None else (ad.action and ad.action.name, ad.action_blend_type,
                                             [(t.name, [st.name for st in t.strips]) for t in ad.nla_tracks])
        if o.type == "MESH":
            me = o.data
            co = np.empty(3 * len(me.vertices), np.float32)
            me.vertices.foreach_get("co", co)
            s["vertices"] = _digest(co)
            keys = me.shape_keys
            if keys is not None:
                blocks = []
                for kb in keys.key_blocks:
                    kco = np.empty(3 * len(kb.data), np.float32)
                    kb.data.foreach_get("co", kco)
                    blocks.append((kb.name, kb.value, kb.mute, _digest(kco)))
                kad = keys.animation_data
                s["keys"] = (blocks, kad and kad.action and kad.action.name)
        state["objects"][o.name] = s
    sc = bl.context.scene
    state["scene"] = (sc.frame_start, sc.frame_end, sc.frame_current, sc.render.fps, sc.render.fps_base,
                      sc.active_clip and sc.active_clip.name, _rna(sc.facedrive))
    return state


def sentence_of(exc: RuntimeError) -> str:
    """The sentence an operator reported (an ERROR report, or the poll message)."""
    text = str(exc).strip()
    if ".poll() " in text:
        return text.split(".poll() ", 1)[1].strip()
    return text.split("Error: ", 1)[1].strip() if "Error: " in text else text


# ---- refusals --------------------------------------------------------------------------------

@refusal("Nothing selected", "Track & Drive", "No active object: select the face mesh")
def no_active_object(ctx):
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("An empty (not a mesh) is active", "Track & Drive", "'Empty' is an empty, not a mesh: select the face mesh")
def not_a_mesh(ctx):
    e = ctx.bl.data.objects.new("Empty", None)
    ctx.bl.context.scene.collection.objects.link(e)
    ctx.bl.context.view_layer.objects.active = e
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("A head linked from another .blend", "Track & Drive",
         "'Sphere' is linked from {tmp}/lib.blend and cannot be changed here: make it local first "
         "(Object ▸ Relations ▸ Make Local)")
def linked_object(ctx):
    bl = ctx.bl
    ctx.mesh()
    bl.ops.wm.save_as_mainfile(filepath=str(ctx.tmp / "lib.blend"))
    bl.ops.wm.read_factory_settings(use_empty=True)
    with bl.data.libraries.load(str(ctx.tmp / "lib.blend"), link=True) as (src, dst):
        dst.objects = ["Sphere"]
    obj = dst.objects[0]
    bl.context.scene.collection.objects.link(obj)
    bl.context.view_layer.objects.active = obj
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("The head is in Edit Mode", "Track & Drive",
         "'FaceDrive head' is in Edit Mode: go back to Object Mode first (Tab), so that no edit is lost")
def edit_mode(ctx):
    ctx.head()
    ctx.bl.ops.object.mode_set(mode="EDIT")
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("A mesh of one triangle", "Track & Drive", "'Tri' has 3 vertices: not a face mesh")
def too_few_vertices(ctx):
    bl = ctx.bl
    me = bl.data.meshes.new("Tri")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 0, 1)], [], [(0, 1, 2)])
    o = bl.data.objects.new("Tri", me)
    bl.context.scene.collection.objects.link(o)
    bl.context.view_layer.objects.active = o
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Two objects share the head's mesh", "Track & Drive",
         "The mesh of 'FaceDrive head' is used by 2 objects; FaceDrive writes a shape key into it: make it "
         "single-user first (Object ▸ Relations ▸ Make Single User)")
def shared_mesh(ctx):
    head = ctx.head()
    twin = head.copy()
    ctx.bl.context.scene.collection.objects.link(twin)
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("The head's shape keys are absolute, not relative", "Track & Drive",
         "The shape keys of 'FaceDrive head' are absolute (not relative): FaceDrive adds a relative key; switch "
         "them to Relative in the Shape Keys panel first")
def absolute_shape_keys(ctx):
    head = ctx.head()
    head.shape_key_add(name="Basis")
    head.shape_key_add(name="Key 1")
    head.data.shape_keys.use_relative = False
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("No clip loaded, none given", "Track & Drive",
         "No movie clip: open one in the Clip Editor, set the scene's active clip, or pass clip_path")
def no_clip(ctx):
    ctx.head()
    return ctx.track_and_drive()


@refusal("A clip path to nothing", "Track & Drive", "No clip at '{tmp}/gone.mp4'")
def missing_clip(ctx):
    ctx.head()
    return ctx.track_and_drive(clip_path=str(ctx.tmp / "gone.mp4"))


@refusal("A .mp4 that is not a movie", "Track & Drive",
         "The clip 'junk.mp4' cannot be tracked: cannot read the movie '{tmp}/junk.mp4': OpenCV/FFmpeg cannot "
         "decode it")
def unreadable_clip(ctx):
    ctx.head()
    (ctx.tmp / "junk.mp4").write_bytes(b"not a movie at all" * 200)
    return ctx.track_and_drive(clip_path=str(ctx.tmp / "junk.mp4"))


@refusal("A folder as the clip path", "Track & Drive",
         "'{tmp}' is a folder: give a movie file, or one image of a numbered sequence")
def folder_as_clip(ctx):
    ctx.head()
    return ctx.track_and_drive(clip_path=str(ctx.tmp))


@refusal("`//take.avi` in a file never saved", "Track & Drive",
         "The clip path '//take.avi' is relative to the .blend file, and this file has not been saved: save it "
         "first, or give an absolute path")
def relative_path_unsaved(ctx):
    ctx.head()
    return ctx.track_and_drive(clip_path="//take.avi")


@refusal("A single still image", "Track & Drive",
         "The clip 'still.jpg' cannot be tracked: '{tmp}/still.jpg' holds 1 frame(s); tracking needs at least 2 "
         "(the neutral frame and one more)")
def one_frame(ctx):
    ctx.head()
    shutil.copy(ctx.fgnet / "franck_00000.jpg", ctx.tmp / "still.jpg")
    return ctx.track_and_drive(clip_path=str(ctx.tmp / "still.jpg"))


@refusal("A video of noise, no face", "Track & Drive",
         "No face in any of the 10 frames of 'grey.avi' (its first shows none): FaceDrive needs a frontal face "
         "looking at the camera; place the points by hand in the Clip Editor (tracks P1 … P14, N) on a frame that "
         "shows it")
def no_face(ctx):
    ctx.head()
    rng = np.random.default_rng(0)
    return ctx.track_and_drive(clip_path=ctx.avi("grey.avi", [rng.integers(90, 110, (240, 320, 3), dtype=np.uint8)
                                                              for _ in range(10)]))


@refusal("A black video", "Track & Drive",
         "No face in any of the 10 frames of 'black.avi' (its first is blank): FaceDrive needs a frontal face "
         "looking at the camera; place the points by hand in the Clip Editor (tracks P1 … P14, N) on a frame that "
         "shows it")
def black_video(ctx):
    ctx.head()
    return ctx.track_and_drive(clip_path=ctx.avi("black.avi", [np.zeros((240, 320, 3), np.uint8)] * 10))


@refusal("A video filmed upside down", "Track & Drive",
         "The face in the first frame of 'upside_down.avi' is upside down: FaceDrive tracks an upright face; rotate "
         "the video first (e.g. re-encode it rotated, or rotate the images)")
def upside_down(ctx):
    import cv2

    ctx.head()
    return ctx.track_and_drive(clip_path=ctx.avi("upside_down.avi", [cv2.rotate(f, cv2.ROTATE_180)
                                                                      for f in ctx.grid_frames(20)]))


@refusal("A video turned on its side", "Track & Drive",
         "The face in the first frame of 'sideways.avi' is turned 90° to the right: FaceDrive tracks an upright "
         "face; rotate the video first (e.g. re-encode it rotated, or rotate the images)")
def sideways(ctx):
    import cv2

    ctx.head()
    return ctx.track_and_drive(clip_path=ctx.avi("sideways.avi", [cv2.rotate(f, cv2.ROTATE_90_CLOCKWISE)
                                                                   for f in ctx.grid_frames(20)]))


def _markers(ctx, clip, pts):
    from facedrive.facedrive_addon.core import points as P

    w, h = clip.size
    for p in P.POINTS:
        t = clip.tracking.tracks.new(name=P.track_name(p), frame=1)
        t.markers.find_frame(1).co = (pts[p.index][0] / w, 1 - pts[p.index][1] / h)


def _fgnet_points(ctx):
    from tests.fixtures.fgnet import fgnet_to_points

    lm = np.load(ctx.shared / "fgnet_talking_face_dev" / "landmarks68_frames0000-0999.npy")
    return fgnet_to_points(lm[:1])[0]


def _fgnet_clip(ctx, n=10):
    for i in range(n):
        shutil.copy(ctx.fgnet / f"franck_{i:05d}.jpg", ctx.tmp / f"f_{i:04d}.jpg")
    return ctx.clip(str(ctx.tmp / "f_0000.jpg"))


@refusal("Hand-placed first-frame markers with the mouth above the eyes", "Track & Drive",
         "The points on the first frame of 'f_0000.jpg' are not an upright face looking at the camera: the mouth "
         "is not below the eyes (the face is turned 175° in the image: upside down); rotate the video upright "
         "first (e.g. in the Clip Editor's Stabilization or by re-encoding)")
def markers_upside_down(ctx):
    ctx.head()
    clip = _fgnet_clip(ctx)
    pts = _fgnet_points(ctx)
    pts[:, 1] = 2 * pts[:, 1].mean() - pts[:, 1]
    pts[:, 0] = 2 * pts[:, 0].mean() - pts[:, 0]
    _markers(ctx, clip, pts)
    return ctx.track_and_drive()


@refusal("First-frame markers of a mirrored (selfie) video, Mirrored Video off", "Track & Drive",
         "The points on the first frame of 'f_0000.jpg' are not an upright face looking at the camera: the "
         "subject's left points are on the wrong side: switch Mirrored Video (on), or swap the left and right "
         "markers")
def markers_mirrored(ctx):
    from facedrive.facedrive_addon.core import points as P

    ctx.head()
    clip = _fgnet_clip(ctx)
    pts = _fgnet_points(ctx)[list(P.mirror_permutation())]
    _markers(ctx, clip, pts)
    return ctx.track_and_drive()


@refusal("Eye corners placed 3 px apart", "Track & Drive",
         "Tracking 'f_0000.jpg' failed: the eye corners P9 and P10 are 3.0 px apart: too close to track a face "
         "(place them on the outer eye corners)")
def eyes_too_close(ctx):
    from facedrive.facedrive_addon.core import points as P

    ctx.head()
    clip = _fgnet_clip(ctx)
    pts = _fgnet_points(ctx)
    mid = 0.5 * (pts[P.index_of("P9")] + pts[P.index_of("P10")])
    pts[P.index_of("P9")] = mid + (1.5, 0)
    pts[P.index_of("P10")] = mid - (1.5, 0)
    _markers(ctx, clip, pts)
    return ctx.track_and_drive()


@refusal("A face out of view for most of the clip", "Track & Drive",
         "The face was lost in 80% of point-frames of 'away.avi', more than Max Lost (50%): nothing was written; "
         "correct markers in the Clip Editor, or raise Max Lost to accept the track")
def face_mostly_away(ctx):
    frames = ctx.grid_frames(75)
    rng = np.random.default_rng(2)
    bg = rng.integers(60, 200, frames[0].shape, dtype=np.uint8)
    ctx.head()
    return ctx.track_and_drive(clip_path=ctx.avi("away.avi", frames[:15] + [bg] * 60))


@refusal("A very dark clip", "Track & Drive",
         "The face was lost in 88% of point-frames of 'dark.avi' (the clip is very dark: its first frame's mean "
         "grey is 7 of 255), more than Max Lost (50%): nothing was written; correct markers in the Clip Editor, "
         "or raise Max Lost to accept the track")
def dark_clip(ctx):
    ctx.head()
    dark = [(f.astype(np.float32) * 0.06).astype(np.uint8) for f in ctx.grid_frames(75)]
    return ctx.track_and_drive(clip_path=ctx.avi("dark.avi", dark))


@refusal("A mesh with no landmarks that is not a face (a sphere)", "Track & Drive",
         "'Sphere' has no landmarks, and none can be found on it: the mesh shows no face (where a nose would be, "
         "nothing stands out of the surface around it: -0.03 eye distances, where a nose stands out 0.06 or "
         "more); add them (Add Landmarks), move them onto the face, then Set Up Rig")
def no_landmarks(ctx):
    ctx.mesh()
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Stored landmarks that are a string", "Track & Drive",
         "The stored landmarks of 'FaceDrive head' are not a set of named positions: remove the property "
         "'facedrive_landmarks' of 'FaceDrive head' (Object Properties ▸ Custom Properties), then Add Landmarks "
         "and Set Up Rig")
def landmarks_string(ctx):
    head = ctx.head()
    head["facedrive_landmarks"] = "oops"
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("A stored landmark with a NaN", "Set Up Rig",
         "The stored landmark P3 of 'FaceDrive head' is not a finite 3D position: remove the property "
         "'facedrive_landmarks' of 'FaceDrive head' (Object Properties ▸ Custom Properties), then Add Landmarks "
         "and Set Up Rig")
def landmark_nan(ctx):
    head = ctx.head()
    lm = head["facedrive_landmarks"].to_dict()
    lm["P3"] = [float("nan"), 0.0, 0.0]
    head["facedrive_landmarks"] = lm
    return lambda: ctx.bl.ops.facedrive.setup_rig()


@refusal("A stored landmark of two numbers", "Set Up Rig",
         "The stored landmark N of 'FaceDrive head' is not a finite 3D position: remove the property "
         "'facedrive_landmarks' of 'FaceDrive head' (Object Properties ▸ Custom Properties), then Add Landmarks "
         "and Set Up Rig")
def landmark_short(ctx):
    head = ctx.head()
    lm = head["facedrive_landmarks"].to_dict()
    lm["N"] = [0.0, 1.0]
    head["facedrive_landmarks"] = lm
    return lambda: ctx.bl.ops.facedrive.setup_rig()


@refusal("Stored landmarks without the jaw pivot", "Track & Drive",
         "The rig of 'FaceDrive head' cannot be built: missing landmarks: JAW (jaw pivot)")
def landmark_missing(ctx):
    head = ctx.head()
    lm = head["facedrive_landmarks"].to_dict()
    del lm["JAW"]
    head["facedrive_landmarks"] = lm
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Head Motion onto a bone the Head Rig does not have", "Track & Drive",
         "The Head Rig 'Rig' has no bone named 'Neck': choose the head's bone under Head Motion, or clear the Rig "
         "to move the face object itself")
def head_bone_missing(ctx):
    bl = ctx.bl
    head = ctx.head()
    rig = bl.data.objects.new("Rig", bl.data.armatures.new("Rig"))
    bl.context.scene.collection.objects.link(rig)
    bl.context.scene.facedrive.head_motion = True
    head.facedrive.head_rig, head.facedrive.head_bone = rig, "Neck"
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Landmark empties with left and right swapped", "Set Up Rig",
         "The rig of 'FaceDrive head' cannot be built: impossible landmark positions: the nose tip is not in "
         "front of the eye corners: left and right may be swapped")
def landmarks_swapped(ctx):
    head = ctx.head()
    assert ctx.bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    for c in head.children:
        c.location.x = -c.location.x
    ctx.bl.context.view_layer.update()
    return lambda: ctx.bl.ops.facedrive.setup_rig()


@refusal("A muscle gain of NaN (set from a script)", "Track & Drive",
         "The gain of zygomatic_major.L on 'FaceDrive head' is not a number ≥ 0: set it in the FaceDrive ▸ "
         "Muscles panel")
def nan_gain(ctx):
    head = ctx.head()
    assert ctx.bl.ops.facedrive.setup_rig() == {"FINISHED"}
    head.facedrive.gains["zygomatic_major.L"].gain = float("nan")
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("A muscle gain of NaN, then Drive", "Drive",
         "The gain of risorius.R on 'FaceDrive head' is not a number ≥ 0: set it in the FaceDrive ▸ Muscles panel")
def nan_gain_drive(ctx):
    head = ctx.head()
    assert ctx.bl.ops.facedrive.setup_rig() == {"FINISHED"}
    head.facedrive.gains["risorius.R"].gain = float("nan")
    return lambda: ctx.bl.ops.facedrive.drive()


@refusal("Neutral frame 500 in a 75-frame clip", "Track & Drive",
         "The neutral frame is 500 frames after the clip's first, but the clip has 75 frames: set Neutral Frame "
         "between 0 and 74")
def neutral_beyond(ctx):
    ctx.head()
    ctx.bl.context.scene.facedrive.neutral_mode = "FRAME"
    ctx.bl.context.scene.facedrive.neutral_offset = 500
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Brow weights all 0", "Track & Drive",
         "The FaceDrive settings of scene 'Scene' are not usable: brow_weights must be 4 finite non-negative "
         "numbers with a positive sum, got (0.0, 0.0, 0.0, 0.0)")
def brow_weights_zero(ctx):
    ctx.head()
    ctx.bl.context.scene.facedrive.brow_weights = (0, 0, 0, 0)
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Fit Curves on a clip with no tracks", "Fit Curves",
         "The clip 'bbaf2n.mpg' has no track for P1, P2, P3, P4, P5, P6, P7, P8, P9, P10, P11, P12, P13, P14, N: "
         "track it first (or name your tracks P1 … P14, N)")
def fit_no_tracks(ctx):
    ctx.head()
    ctx.clip(ctx.grid)
    return lambda: ctx.bl.ops.facedrive.fit_curves()


@refusal("Fit Curves with the track P5 deleted", "Fit Curves",
         "The clip 'bbaf2n.mpg' has no track for P5: track it first (or name your tracks P1 … P14, N)")
def fit_missing_track(ctx):
    ctx.head()
    clip = ctx.clip(ctx.grid)
    assert ctx.bl.ops.facedrive.track_clip() == {"FINISHED"}
    delete_track(ctx.bl, clip, next(t.name for t in clip.tracking.tracks if t.name.startswith("P5 ")))
    return lambda: ctx.bl.ops.facedrive.fit_curves()


@refusal("Fit Curves with every marker muted", "Fit Curves",
         "The clip 'bbaf2n.mpg' has point markers on 0 frame(s); the curves need at least 2")
def fit_all_muted(ctx):
    ctx.head()
    clip = ctx.clip(ctx.grid)
    assert ctx.bl.ops.facedrive.track_clip() == {"FINISHED"}
    for t in clip.tracking.tracks:
        for m in t.markers:
            m.mute = True
    return lambda: ctx.bl.ops.facedrive.fit_curves()


@refusal("A track whose markers are all muted (P7)", "Fit Curves",
         "The curves cannot be computed: no trusted position in any frame for P7 (lower eyelid L): place or "
         "correct these points")
def fit_point_never_found(ctx):
    ctx.head()
    clip = ctx.clip(ctx.grid)
    assert ctx.bl.ops.facedrive.track_clip() == {"FINISHED"}
    for m in next(t for t in clip.tracking.tracks if t.name.startswith("P7 ")).markers:
        m.mute = True
    return lambda: ctx.bl.ops.facedrive.fit_curves()


@refusal("Set Up Rig on a mesh with no landmarks that is not a face", "Set Up Rig",
         "'Sphere' has no landmarks, and none can be found on it: the mesh shows no face (where a nose would be, "
         "nothing stands out of the surface around it: -0.03 eye distances, where a nose stands out 0.06 or "
         "more); add them (Add Landmarks), move them onto the face, then Set Up Rig")
def rig_no_landmarks(ctx):
    ctx.mesh()
    return lambda: ctx.bl.ops.facedrive.setup_rig()


@refusal("Landmark empties with the mouth above the eyes", "Set Up Rig",
         "The rig of 'FaceDrive head' cannot be built: impossible landmark positions: the nose tip is not in "
         "front of the eye corners: left and right may be swapped")
def rig_upside_down(ctx):
    head = ctx.head()
    assert ctx.bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    for c in head.children:
        c.location.z = -c.location.z
    ctx.bl.context.view_layer.update()
    return lambda: ctx.bl.ops.facedrive.setup_rig()


@refusal("Add Landmarks on a flat plane", "Add Landmarks",
         "No landmarks can be guessed on 'Plane': the mesh is flat: no head to place landmarks on")
def landmarks_on_plane(ctx):
    ctx.mesh("primitive_plane_add")
    return lambda: ctx.bl.ops.facedrive.add_landmarks()


@refusal("A head with a NaN vertex", "Track & Drive",
         "The rig of 'FaceDrive head' cannot be built: rest positions contain NaN or infinite coordinates (1 "
         "vertices)")
def nan_vertex(ctx):
    head = ctx.head()
    head.data.vertices[100].co = (float("nan"), 0.0, 0.0)
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("A fault while writing the curves (after the tracks, the rig and the action were written)",
         "Track & Drive",
         "Track & Drive could not finish (OSError: disk full); the file is as it was before")
def fault_in_write_fit(ctx):
    from facedrive.facedrive_addon import fcurves

    ctx.head()
    real, calls = fcurves.keyed_curve, []

    def failing(*a, **kw):
        calls.append(1)
        if len(calls) == 7:
            raise OSError("disk full")
        return real(*a, **kw)

    ctx.monkeypatch.setattr(fcurves, "keyed_curve", failing)
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("A fault on the first driven frame (after everything else was written)", "Track & Drive",
         "'FaceDrive head' could not be driven (MemoryError: out of memory); the file is as it was before")
def fault_in_first_frame(ctx):
    from facedrive.facedrive_addon import handler

    ctx.head()

    def failing(*a, **kw):
        raise MemoryError("out of memory")

    ctx.monkeypatch.setattr(handler.rig_io, "write_key", failing)
    return ctx.track_and_drive(clip_path=ctx.grid)


@refusal("Track Face with nothing to track", "Track Face",
         "No movie clip: open one in the Clip Editor or set the scene's active clip")
def track_no_clip(ctx):
    return lambda: ctx.bl.ops.facedrive.track_clip()


@refusal("Fit Curves with no clip", "Fit Curves",
         "No movie clip: open one in the Clip Editor or set the scene's active clip")
def fit_no_clip(ctx):
    ctx.head()
    return lambda: ctx.bl.ops.facedrive.fit_curves()


@refusal("Bake on a mesh without a rig", "Bake to Shape Keys",
         "'Sphere' has no FaceDrive rig: run Set Up Rig (or Track & Drive) first")
def bake_no_rig(ctx):
    ctx.mesh()
    return lambda: ctx.bl.ops.facedrive.bake()


@refusal("Export ARKit CSV into a folder that is a file", "Export ARKit CSV",
         "'{tmp}/notes.txt' is a file, not a folder: choose where the CSV goes")
def export_into_a_file(ctx):
    ctx.driven()
    (ctx.tmp / "notes.txt").write_text("not a folder")
    return lambda: ctx.bl.ops.facedrive.export_live_link(filepath=str(ctx.tmp / "notes.txt" / "capture.csv"))


def _arkit_mesh(ctx):
    obj = ctx.mesh()
    obj.shape_key_add(name="Basis")
    obj.shape_key_add(name="jawOpen")
    return obj


@refusal("Import ARKit CSV from a CSV that is not a capture", "Import ARKit CSV",
         "'notes.csv' cannot be read as a Live Link Face CSV: no 'Timecode' column; the file is as it was before")
def import_not_a_capture(ctx):
    _arkit_mesh(ctx)
    (ctx.tmp / "notes.csv").write_text("name,value\nsmile,1\n")
    return lambda: ctx.bl.ops.facedrive.import_live_link(filepath=str(ctx.tmp / "notes.csv"))


@refusal("Import ARKit CSV onto shape keys animated by an action of the user's", "Import ARKit CSV",
         "The shape keys of 'Sphere' are already animated by the action 'Mine' (unassign it in the Dope Sheet's "
         "Shape Key Editor first); the file is as it was before")
def import_over_the_users_action(ctx):
    obj = _arkit_mesh(ctx)
    keys = obj.data.shape_keys
    keys.key_blocks["jawOpen"].keyframe_insert("value", frame=1)
    keys.animation_data.action.name = "Mine"
    (ctx.tmp / "capture.csv").write_text("Timecode,BlendShapeCount,JawOpen\n00:00:00:00.000,1,0.5\n")
    return lambda: ctx.bl.ops.facedrive.import_live_link(filepath=str(ctx.tmp / "capture.csv"))


@pytest.mark.shared_data
@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refusal(bl, tmp_path, shared_data, case, monkeypatch):
    ctx = Ctx(bl, tmp_path, shared_data, monkeypatch)
    action = case.make(ctx)
    before = file_state(bl)
    with pytest.raises(RuntimeError) as err:
        action()
    assert sentence_of(err.value) == case.sees.format(tmp=tmp_path)
    assert file_state(bl) == before


def test_the_table_has_forty_refusals():
    assert len(CASES) >= 40 and len({c.id for c in CASES}) == len(CASES)


# ---- kept: what FaceDrive handles instead of refusing -------------------------------------------

def _key_co(kb):
    co = np.empty(3 * len(kb.data), np.float32)
    kb.data.foreach_get("co", co)
    return co.reshape(-1, 3)


@kept("The user's own shape key `FD smile`, a key named `FaceDrive`, properties `fd_notes` and "
      "`facedrive_version_i_used`",
      "Track & Drive writes into its own key `FaceDrive.001`; Clear removes only what FaceDrive made",
      "the user's keys (data and values) and properties")
def test_clear_keeps_the_users_own_data(bl, head, grid_clip):
    head.shape_key_add(name="Basis", from_mix=False)
    smile = head.shape_key_add(name="FD smile", from_mix=False)
    mine = head.shape_key_add(name="FaceDrive", from_mix=False)
    co = _key_co(smile)
    co[:, 2] += 0.002
    smile.data.foreach_set("co", co.ravel())
    smile.value, mine.value = 0.4, 0.2
    head["fd_notes"] = "mine"
    head["facedrive_version_i_used"] = "0.1"
    want = {k.name: (_key_co(k).copy(), k.value) for k in head.data.shape_keys.key_blocks}
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert head.facedrive.drive_key == "FaceDrive.001"
    bl.context.scene.frame_set(30)
    keys = head.data.shape_keys.key_blocks
    for name, (co, value) in want.items():
        assert np.array_equal(_key_co(keys[name]), co) and keys[name].value == pytest.approx(value), name
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    keys = head.data.shape_keys.key_blocks
    assert [k.name for k in keys] == ["Basis", "FD smile", "FaceDrive"]
    for name, (co, value) in want.items():
        assert np.array_equal(_key_co(keys[name]), co) and keys[name].value == pytest.approx(value), name
    assert head["fd_notes"] == "mine" and head["facedrive_version_i_used"] == "0.1"
    assert not any(k in head.keys() for k in ("fd_mouth", "fd_fit", "fd_coefficients", "fd_mouth_raw"))


@kept("The `FaceDrive` shape key renamed by the user", "Driving goes on in the renamed key; Clear removes it",
      "no second key is made")
def test_a_renamed_drive_key_is_followed(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    scene = bl.context.scene
    head.data.shape_keys.key_blocks["FaceDrive"].name = "my face drive"
    scene.frame_set(40)
    assert head.facedrive.driving and head.facedrive.drive_key == "my face drive"
    assert bl.ops.facedrive.drive() == {"FINISHED"}
    assert [k.name for k in head.data.shape_keys.key_blocks] == ["Basis", "my face drive"]
    before = _key_co(head.data.shape_keys.key_blocks["my face drive"]).copy()
    scene.frame_set(10)
    assert not np.array_equal(_key_co(head.data.shape_keys.key_blocks["my face drive"]), before)
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    assert head.data.shape_keys is None


@kept("Add Sample Head → Track & Drive → Clear → Track & Drive", "the same rig twice",
      "the landmarks that came with the sample head")
def test_clear_keeps_landmarks_that_came_with_the_mesh(bl, head, grid_clip):
    from facedrive.facedrive_addon import rig_io

    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    first = rig_io.driver_for(head).touched.size
    lm = head["facedrive_landmarks"].to_dict()
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    assert head["facedrive_landmarks"].to_dict() == lm
    assert bl.ops.facedrive.track_and_drive() == {"FINISHED"}
    assert rig_io.driver_for(head).touched.size == first and len(head.facedrive.gains) > 0


@kept("A 25 fps clip in a 24 fps (or 60 fps) scene",
      "Track & Drive sets the scene to 25 fps and says so (Match Clip Frame Rate off: it says how much faster "
      "or slower the face plays); Clear sets the rate and the frame range back", "the scene's rate and range")
def test_a_clip_at_another_frame_rate(bl, head, grid_clip):
    scene = bl.context.scene
    scene.render.fps, scene.frame_start, scene.frame_end = 24, 5, 300
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert (scene.render.fps, scene.render.fps_base) == (25, 1.0)
    assert "scene frame rate set to the clip's 25 fps (was 24" in head.facedrive.details
    assert (scene.frame_start, scene.frame_end) == (1, 75)
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    assert (scene.render.fps, scene.frame_start, scene.frame_end) == (24, 5, 300)
    scene.render.fps = 60
    scene.facedrive.match_clip_fps = False
    assert bl.ops.facedrive.track_and_drive() == {"FINISHED"}
    assert scene.render.fps == 60
    assert "the clip is 25 fps and the scene 60 fps" in head.facedrive.status
    assert "plays 140% faster than the video" in head.facedrive.status


@kept("40 identical frames; 75 copies of one frame with pixel noise",
      "every curve stays 0, and the report says no curve moved above the noise floor", "—")
def test_a_still_face_gives_still_curves(bl, head, tmp_path, shared_data):
    import cv2

    frame = cv2.imread(str(shared_data / "fgnet_talking_face_dev" / "frames" / "franck_00000.jpg"))
    rng = np.random.default_rng(3)
    ctx = Ctx(bl, tmp_path, shared_data)
    for name, frames in (("same.avi", [frame] * 40),
                         ("noisy.avi", [np.clip(frame + rng.normal(0, 2.0, frame.shape), 0, 255).astype(np.uint8)
                                        for _ in range(75)])):
        assert bl.ops.facedrive.track_and_drive(clip_path=ctx.avi(name, frames)) == {"FINISHED"}, name
        scene = bl.context.scene
        top = 0.0
        for f in range(scene.frame_start, scene.frame_end + 1):
            scene.frame_set(f)
            top = max(top, *(head[p] for p in ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")))
        assert top <= 0.05, (name, top)
        assert "no motion above the noise floor" in head.facedrive.details, name
        assert bl.ops.facedrive.clear() == {"FINISHED"}


@kept("A face that pans out of the frame and comes back",
      "its markers are muted while it is away and it is tracked again when it returns; the report says how "
      "much of the clip has a face", "—")
def test_a_face_that_leaves_and_returns(bl, head, tmp_path, shared_data):
    ctx = Ctx(bl, tmp_path, shared_data)
    frames = ctx.grid_frames(75)
    h, w = frames[0].shape[:2]
    rng = np.random.default_rng(4)
    bg = rng.integers(60, 200, frames[0].shape, dtype=np.uint8)
    clip_frames = []
    for i, f in enumerate(frames):
        s = int(w * min(1.0, max(0.0, (i - 15) / 10, 0.0)) if i < 35 else w * max(0.0, (50 - i) / 10))
        c = bg.copy()
        if s < w:
            c[:, s:] = f[:, :w - s]
        clip_frames.append(c)
    assert bl.ops.facedrive.track_and_drive(clip_path=ctx.avi("pan.avi", clip_frames)) == {"FINISHED"}
    clip = bl.context.scene.active_clip
    n9 = next(t for t in clip.tracking.tracks if t.name.startswith("P9 "))
    assert all(n9.markers.find_frame(f, exact=True).mute for f in range(27, 38))       # the face is away
    assert not any(n9.markers.find_frame(f, exact=True).mute for f in range(60, 76))   # and back
    assert "a face in" in head.facedrive.details and "out of view on" in head.facedrive.details


@kept("A clip that opens on black and fades in (or on a title card, or before the person is in view)",
      "Track & Drive tracks from the first frame that shows the face once the picture's brightness holds, and "
      "says so; the frames before it get no markers", "—")
def test_a_clip_that_fades_in(bl, head, tmp_path, shared_data):
    ctx = Ctx(bl, tmp_path, shared_data)
    frames = ctx.grid_frames(75)
    black = [np.zeros_like(frames[0])] * 5
    fade = [(f * ((k + 1) / 9)).astype(np.uint8) for k, f in enumerate(frames[:8])]
    assert bl.ops.facedrive.track_and_drive(clip_path=ctx.avi("fade.avi", black + fade + frames[8:])) == {"FINISHED"}
    scene = bl.context.scene
    clip = scene.active_clip
    start = 15                      # clip frame 15 (GRID frame 9): the first as bright as the one before it
    for t in clip.tracking.tracks:
        assert t.markers[0].frame == start and t.markers[0].is_keyed and len(t.markers) == 80 - start + 1
    assert "no face on the first 14 frame(s) of 'fade.avi': tracked from frame 15 of fade.avi" in head.facedrive.details
    assert scene.frame_start == 1 and scene.frame_end == 80                  # the clip's range, as always
    scene.frame_set(40)
    assert head.facedrive.driving and head["fd_mouth"] > 0.0
    held = []
    for f in (1, 8, start):
        scene.frame_set(f)
        held.append(head["fd_mouth"])
    assert held[0] == held[1] == held[2]                                    # the first value, before it


@kept("A phone's portrait video (stored sideways, with the flag that turns it upright)",
      "tracked as Blender shows it, upright: the markers sit on the face in the Clip Editor", "—")
def test_a_phone_portrait_video(bl, head, tmp_path, shared_data):
    import cv2

    from tests.fixtures.fgnet import fgnet_to_points
    from tests.fixtures.footage import flagged_movie

    pytest.importorskip("av")
    ctx = Ctx(bl, tmp_path, shared_data)
    path = tmp_path / "phone.mp4"                       # lossless: the frames as FGNet's, for the annotation
    flagged_movie(path, [cv2.imread(str(ctx.fgnet / f"franck_{k:05d}.jpg")) for k in range(30)], lossless=True)
    assert bl.ops.facedrive.track_and_drive(clip_path=str(path)) == {"FINISHED"}
    clip = bl.context.scene.active_clip
    assert tuple(clip.size) == (720, 576)
    from facedrive.facedrive_addon import workflow

    pts, _, _ = workflow.points_from_clip(clip)
    truth = fgnet_to_points(np.load(shared_data / "fgnet_talking_face_dev" / "landmarks68_frames0000-0999.npy"))
    e = np.linalg.norm(truth[:30, 8] - truth[:30, 9], axis=1)
    err = np.median(np.linalg.norm(pts - truth[:30], axis=2), axis=1) / e
    assert err[0] <= 0.05 and np.median(err) <= 0.05, err.round(3)      # issue 15's automatic start


@kept("A muscle gain of 1e9 typed in a script", "held at the top of the range (10)", "—")
def test_a_huge_gain_is_held(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    gain = head.facedrive.gains["zygomatic_major.L"]
    kb = head.data.shape_keys.key_blocks[head.facedrive.drive_key]
    scene = bl.context.scene
    frames = range(1, 76, 4)
    gain.gain = 10.0
    at_ten = []
    for f in frames:
        scene.frame_set(f)
        at_ten.append(_key_co(kb).copy())
    gain.gain = 1e9
    assert gain.gain == 10.0
    for f, want in zip(frames, at_ten):
        scene.frame_set(f)
        assert np.array_equal(_key_co(kb), want), f                   # exactly as with the top gain


@kept("A head with scale (−1, −1, −1)", "Add Landmarks draws empties 1.5% of the head's size", "—")
def test_landmark_empties_under_a_negative_scale(bl, head):
    head.scale = (-1, -1, -1)
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    sizes = {c.empty_display_size for c in head.children if c.get("facedrive_landmark")}
    height = max(head.dimensions)
    assert len(sizes) == 1 and 0.005 * height < sizes.pop() < 0.03 * height


@kept("A zero-byte image in the middle of a sequence", "the report names the file (f_0005.jpg)", "—")
def test_a_broken_frame_is_named_by_its_file(bl, head, tmp_path, shared_data):
    src = shared_data / "fgnet_talking_face_dev" / "frames"
    for i in range(1, 21):
        shutil.copy(src / f"franck_{i - 1:05d}.jpg", tmp_path / f"f_{i:04d}.jpg")
    (tmp_path / "f_0005.jpg").write_bytes(b"")
    clip = bl.data.movieclips.load(str(tmp_path / "f_0001.jpg"))
    bl.context.scene.active_clip = clip
    _markers(Ctx(bl, tmp_path, shared_data), clip, _fgnet_points(Ctx(bl, tmp_path, shared_data)))
    assert bl.ops.facedrive.track_and_drive() == {"FINISHED"}
    assert "1 unreadable or blank frame(s): f_0005.jpg" in head.facedrive.details


@kept("The NLA track of the fit deleted while driving", "driving stops with the reason, once", "—")
def test_a_deleted_fit_track_stops_driving_with_the_reason(bl, head, grid_clip, capfd):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    ad = head.animation_data
    ad.nla_tracks.remove(ad.nla_tracks["FaceDrive fit"])
    for f in (10, 11, 12):
        bl.context.scene.frame_set(f)
    assert not head.facedrive.driving
    assert "the NLA track with the FaceDrive fit of 'FaceDrive head' was deleted" in head.facedrive.error
    assert capfd.readouterr().err.count("FaceDrive: stopped driving") == 1


@kept("The face object deleted while driving", "nothing to drive; no error", "—")
def test_face_deleted_while_driving(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    bl.data.objects.remove(head)
    for f in (5, 6, 7):
        bl.context.scene.frame_set(f)


@kept("Markers of P5 deleted on frames 20–30 in the Clip Editor", "Fit Curves bridges the gap and says so "
      "(P5 … longest gap 11)", "—")
def test_tracks_with_gaps_are_bridged(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    clip = bl.context.scene.active_clip
    t = next(t for t in clip.tracking.tracks if t.name.startswith("P5 "))
    for f in range(20, 31):
        t.markers.delete_frame(f)
    assert bl.ops.facedrive.fit_curves() == {"FINISHED"}
    assert "P5 " in head.facedrive.details and "(longest gap 11)" in head.facedrive.details
    bl.context.scene.frame_set(25)
    assert np.isfinite(head["fd_eye_l"])


kept("An image sequence opened at `f_0010.png`; a variable-frame-rate .mkv; an .mpg with start frame 101 and "
     "offset 10; an .mp4 with an offset", "the frame tracked is the frame Blender shows for that clip frame "
     "(checked against Blender's own decode: tests/blender/test_frames_in_step.py)", "—")(None)
kept("`keyframe_insert` / the Graph Editor's Insert Keyframe on `fd_mouth`, as the README says",
     "only the keyed stretch changes, to exactly the keyed value "
     "(tests/blender/test_track_and_drive.py)", "the fit outside it")(None)
