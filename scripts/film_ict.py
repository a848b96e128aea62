"""Film an ICT-FaceKit face (MIT) performing known expression weights: a real face's shapes, driven by
its own light-stage expression scans as shape keys, rendered as a camera in front of it sees it.

    .venv/bin/python scripts/film_ict.py [--out DIR] [--frames 150] [--size 360] [--face SEED]

The answer is known: each frame's weights of ``jawOpen``, ``eyeBlink_L/R``, ``mouthSmile_L/R`` and the
four brow raisers, which are, on FaceDrive's calibrated scale, the five curves (the scale's full range is
each scan's own motion). ``tests/blender/test_known_weights.py`` tracks such a film and compares the
curves with the weights.

The head is built as an importer leaves it: the mesh in the file's own axes and units (centimetres, Y
up, the face toward +Z) and a 90° turn and a 0.01 scale on the object. ICT's head has no skin texture:
the skin is painted here from its landmarks (lips, brows, lid margins, iris) with freckles that stay on
the skin as it moves (a texture of the rest position), the texture a tracker follows on real skin.
The transparent layers over the eyes (tear film, occlusion) and the lashes (cards for a hair texture)
are left out; the upper lid's margin is painted dark instead.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

from facedrive_addon.samples.head import _srgb_to_linear as _srgb  # noqa: E402  (the sample head's colours)
from facedrive_addon.samples.performance import _bump, _plateau  # noqa: E402  (the known performances' shapes)
from ict import ICT  # noqa: E402
from scan_match import SCAN_OF, SKIN as SKIN_PART  # noqa: E402

FPS = 25
SKIN = range(SKIN_PART.start, SKIN_PART.stop)     # face, head and neck (ICT's README ranges)
MOUTH_SOCKET = range(11248, 13294)
EYE_SOCKETS = range(13294, 14062)
GUMS_TONGUE = range(14062, 17039)
TEETH = range(17039, 21451)
EYEBALLS = (range(21451, 23021), range(23021, 24591))
LEFT_OUT = range(24591, 26719)      # tear film, eye blends, occlusion (transparent layers in ICT) and
                                    # the lashes (cards for a hair texture: solid, they are dark rings)

CHANNELS = SCAN_OF
"""FaceDrive's curves → the scan shapes that make each one's full expression (one weight drives them)."""


def performance(n_frames: int = 150, fps: float = FPS) -> np.ndarray:
    """A known performance: (F, 5) weights of the five channels (:data:`CHANNELS`), 0 at rest.

    The jaw opens twice (0.8, then 0.5), the smile rises and holds at 0.8 and the brows lift to 0.9 while
    it holds, both eyes blink twice (0.25 s: a real blink's length) and the left eye winks alone; the
    first half second is at rest. Channels overlap, so that one that leaks into another shows.
    """
    if n_frames < 50:
        raise ValueError(f"the performance needs at least 50 frames (2 s), got {n_frames}")
    t = np.arange(n_frames) / fps * (150 / n_frames)          # the same performance at any length

    def bump(c, w, a=1.0):
        return a * _bump(t, c, w)

    def hold(a, b, ramp, h):
        return h * _plateau(t, a, b, ramp)

    mouth = bump(1.3, 0.25, 0.8) + bump(4.6, 0.2, 0.5)
    both = bump(0.9, 0.06) + bump(3.5, 0.06)
    eye_l = both + bump(5.4, 0.12, 0.9)
    smile = hold(2.0, 4.2, 0.4, 0.8)
    brow = bump(3.0, 0.35, 0.9)
    w = np.stack([mouth, eye_l, both, smile, brow], axis=1)
    w[t < 0.5] = 0.0
    return np.clip(w, 0.0, 1.0)


# ---- the painted head --------------------------------------------------------------------------

def _polyline_distance(xy, line):
    """Distance of each 2D point to a polyline, and the position along it (0 … 1)."""
    best, along = np.full(len(xy), np.inf), np.zeros(len(xy))
    lengths = np.linalg.norm(np.diff(line, axis=0), axis=1)
    start = np.r_[0.0, np.cumsum(lengths)] / lengths.sum()
    for k, (a, b) in enumerate(zip(line[:-1], line[1:])):
        ab = b - a
        s = np.clip((xy - a) @ ab / (ab @ ab), 0.0, 1.0)
        d = np.linalg.norm(xy - (a + s[:, None] * ab), axis=1)
        closer = d < best
        best[closer] = d[closer]
        along[closer] = start[k] + s[closer] * (start[k + 1] - start[k])
    return best, along


def _inside(xy, polygon):
    """Even-odd rule: is each 2D point inside the closed polygon?"""
    inside = np.zeros(len(xy), bool)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0)):
        crosses = (a[1] > xy[:, 1]) != (b[1] > xy[:, 1])
        x = a[0] + (xy[:, 1] - a[1]) * (b[0] - a[0]) / np.where(b[1] == a[1], 1e-12, b[1] - a[1])
        inside ^= crosses & (xy[:, 0] < x)
    return inside


def paint(ict: ICT, vertices: np.ndarray | None = None):
    """The head's paint: (N, 4) linear RGBA per vertex and the sharp features as signed fields in cm
    (positive inside, the edge at 0), each with its colour: ``{name: (field, rgb)}``. The fields are
    interpolated across faces and cut at 0 by the shader, so their edges are sharper than the mesh."""
    v = ict.neutral if vertices is None else vertices
    n = len(v)
    lm = v[ict.landmarks68]
    col = np.tile(_srgb((0.80, 0.60, 0.50)), (n, 1))
    for part, rgb in ((MOUTH_SOCKET, (0.22, 0.07, 0.07)), (EYE_SOCKETS, (0.55, 0.30, 0.28)),
                      (GUMS_TONGUE, (0.62, 0.28, 0.28)), (TEETH, (0.86, 0.84, 0.76))):
        col[part.start:part.stop] = _srgb(rgb)
    skin = np.zeros(n, bool)
    skin[SKIN.start:SKIN.stop] = True
    xy = v[:, :2]
    fields = {}
    # Rosy cheeks.
    for sx in (1, -1):
        d = np.linalg.norm(v - (sx * 4.2, -0.5, 10.5), axis=1)
        w = (0.25 * np.exp(-(d / 2.2) ** 2) * skin)[:, None]
        col = col * (1 - w) + _srgb((0.86, 0.48, 0.44)) * w
    # Lips: inside the outer lip contour (landmarks 48–59), seen from the front, on the face's front.
    front = skin & (v[:, 2] > lm[48, 2] - 1.2)
    outer = lm[48:60, :2]
    d, _ = _polyline_distance(xy, np.vstack([outer, outer[:1]]))
    fields["lips"] = (np.where(front, np.where(_inside(xy, outer), d, -d), -1.0), (0.60, 0.28, 0.28))
    # Brows: a band along each brow's landmarks (17–21, 22–26), a little below them, thinning outward.
    brow = np.full(n, -1.0)
    for ids, outer_end_first in ((range(17, 22), True), (range(22, 27), False)):
        line = lm[list(ids), :2] - (0.0, 0.15)
        d, s = _polyline_distance(xy, line)
        s = 1.0 - s if outer_end_first else s           # 0 at the inner end, 1 at the outer one
        half = 0.42 - 0.2 * s
        near = skin & (v[:, 2] > lm[list(ids), 2].min() - 1.5)
        brow = np.maximum(brow, np.where(near, half - d, -1.0))
    fields["brows"] = (brow, (0.20, 0.13, 0.09))
    # Lid margins: a dark line at the upper lid's, a finer one at the lower's, near each eye.
    lids = np.full(n, -1.0)
    for upper, lower in (((36, 37, 38, 39), (36, 41, 40, 39)), ((42, 43, 44, 45), (42, 47, 46, 45))):
        centre = lm[list(upper) + list(lower)].mean(axis=0)
        near = skin & (np.linalg.norm(v - centre, axis=1) < 2.5)
        for ids, half in ((upper, 0.09), (lower, 0.05)):
            d, _ = _polyline_distance(xy, lm[list(ids), :2])
            lids = np.maximum(lids, np.where(near, half - d, -1.0))
    fields["lids"] = (lids, (0.12, 0.07, 0.06))
    # Eyeballs: sclera, an iris of 30° and a pupil of 11° about the eye's forward axis (+Z).
    iris, pupil = np.full(n, -1.0), np.full(n, -1.0)
    for part in EYEBALLS:
        idx = np.arange(part.start, part.stop)
        c = v[idx].mean(axis=0)
        r = v[idx] - c
        radius = np.linalg.norm(r, axis=1)
        angle = np.arccos(np.clip(r[:, 2] / radius, -1.0, 1.0))
        col[idx] = _srgb((0.86, 0.83, 0.79))
        iris[idx] = (math.radians(30) - angle) * radius
        pupil[idx] = (math.radians(11) - angle) * radius
    fields["iris"] = (iris, (0.30, 0.19, 0.11))
    fields["pupil"] = (pupil, (0.02, 0.02, 0.02))
    return np.c_[np.clip(col, 0, 1), np.ones(n)], fields, skin


def vertex_colours(ict: ICT, vertices: np.ndarray | None = None, leave_out: tuple = ()) -> np.ndarray:
    """The paint as one linear RGB per vertex (N, 3): the sharp fields mixed in over ±0.03 cm of their
    edges, as the shader does, but only at the vertices (what a mesh's colour attribute holds). Fields
    named in ``leave_out`` (e.g. ``"brows"``) are not painted."""
    col, fields, _ = paint(ict, vertices)
    out = col[:, :3].copy()
    for name, (field, rgb) in fields.items():
        if name in leave_out:
            continue
        w = np.clip((field + 0.03) / 0.06, 0.0, 1.0)[:, None]
        out = out * (1 - w) + np.asarray(_srgb(rgb)) * w
    return out


def _material(name: str, fields: dict):
    """Vertex colour, freckles on the skin (a Voronoi texture of the rest position, in cm) and each sharp
    field mixed in where it is above 0 (over 0.03 cm)."""
    import bpy

    mat = bpy.data.materials.new(name)
    if bpy.app.version < (5, 0, 0):
        mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes.get("Principled BSDF")
    bsdf.inputs["Roughness"].default_value = 0.5

    def sock(sockets, name, kind):
        return next(x for x in sockets if x.name == name and x.type == kind)

    def attr(attr_name, socket):
        node = nt.nodes.new("ShaderNodeAttribute")
        node.attribute_name = attr_name
        return node.outputs[socket]

    colour = attr("Col", "Color")
    # Freckles: spots of 0.07 cm in cells of 0.33 cm, darker by up to 30%, on the skin only.
    vor = nt.nodes.new("ShaderNodeTexVoronoi")
    vor.inputs["Scale"].default_value = 3.0
    nt.links.new(attr("fd_rest", "Vector"), vor.inputs["Vector"])
    spot = nt.nodes.new("ShaderNodeMapRange")
    spot.inputs["From Min"].default_value, spot.inputs["From Max"].default_value = 0.12, 0.3
    spot.inputs["To Min"].default_value, spot.inputs["To Max"].default_value = 0.7, 1.0
    nt.links.new(vor.outputs["Distance"], spot.inputs["Value"])
    skin = nt.nodes.new("ShaderNodeMix")
    skin.data_type = "FLOAT"
    sock(skin.inputs, "A", "VALUE").default_value = 1.0
    nt.links.new(attr("fd_skin", "Fac"), sock(skin.inputs, "Factor", "VALUE"))
    nt.links.new(spot.outputs["Result"], sock(skin.inputs, "B", "VALUE"))
    mul = nt.nodes.new("ShaderNodeMix")
    mul.data_type, mul.blend_type = "RGBA", "MULTIPLY"
    sock(mul.inputs, "Factor", "VALUE").default_value = 1.0
    nt.links.new(colour, sock(mul.inputs, "A", "RGBA"))
    nt.links.new(sock(skin.outputs, "Result", "VALUE"), sock(mul.inputs, "B", "RGBA"))
    out = sock(mul.outputs, "Result", "RGBA")
    for field, (_, rgb) in fields.items():
        edge = nt.nodes.new("ShaderNodeMapRange")
        edge.inputs["From Min"].default_value, edge.inputs["From Max"].default_value = -0.03, 0.03
        nt.links.new(attr("fd_" + field, "Fac"), edge.inputs["Value"])
        mix = nt.nodes.new("ShaderNodeMix")
        mix.data_type = "RGBA"
        nt.links.new(edge.outputs["Result"], sock(mix.inputs, "Factor", "VALUE"))
        nt.links.new(out, sock(mix.inputs, "A", "RGBA"))
        sock(mix.inputs, "B", "RGBA").default_value = (*_srgb(rgb), 1.0)
        out = sock(mix.outputs, "Result", "RGBA")
    nt.links.new(out, bsdf.inputs["Base Color"])
    return mat


def add_ict_head(collection, ict: ICT, keys=None, face: int | None = None, name: str = "ICT head"):
    """The ICT head as an OBJ import leaves it (file axes and units on the mesh; the object turned 90°
    about X and scaled 0.01), painted, with the named expression scans (default: every one the five
    channels use) as shape keys; ``face``: the neutral (None) or :meth:`ICT.sampled_face` of that seed.
    Returns the object and its fifteen points in object space (cm)."""
    import bpy

    from facedrive.facedrive_addon import mesh_io

    v = ict.neutral if face is None else ict.sampled_face(face)
    keep = np.ones(len(v), bool)
    keep[LEFT_OUT.start:LEFT_OUT.stop] = False
    new_index = np.cumsum(keep) - 1
    faces = [[int(new_index[i]) for i in f] for f in ict.polygons if keep[f].all()]
    colours, fields, skin = paint(ict, v)
    me = mesh_io.new_mesh(name, v[keep], faces, colours[keep])
    me.polygons.foreach_set("use_smooth", np.ones(len(me.polygons), bool))
    rest = me.attributes.new("fd_rest", "FLOAT_VECTOR", "POINT")
    rest.data.foreach_set("vector", v[keep].astype(np.float32).ravel())
    for attr_name, values in [("fd_skin", skin.astype(np.float32))] + [("fd_" + k, f) for k, (f, _) in fields.items()]:
        a = me.attributes.new(attr_name, "FLOAT", "POINT")
        a.data.foreach_set("value", np.asarray(values, np.float32)[keep])
    me.materials.append(_material(name + " paint", fields))
    obj = bpy.data.objects.new(name, me)
    collection.objects.link(obj)
    obj.rotation_euler = (math.pi / 2, 0.0, 0.0)
    obj.scale = (0.01, 0.01, 0.01)
    keys = sorted({k for ks in CHANNELS.values() for k in ks}) if keys is None else list(keys)
    obj.shape_key_add(name="Basis", from_mix=False)
    for k in keys:
        kb = obj.shape_key_add(name=k, from_mix=False)
        kb.points.foreach_set("co", (v + ict.expressions[k])[keep].astype(np.float32).ravel())
    return obj, ict.points(v)


def key_weights(obj, weights: np.ndarray, first: int = 1, channels: dict | None = None) -> None:
    """Key each channel's weight (F, C) on its scan shapes (``channels``: name → scans, default
    :data:`CHANNELS`), one linear key per frame."""
    from facedrive.facedrive_addon import fcurves

    kd = obj.data.shape_keys
    action, curves = fcurves.new_action("ICT known weights", kd)
    kd.animation_data_create().action = action
    if hasattr(action, "slots"):
        kd.animation_data.action_slot = action.slots[0]
    frames = np.arange(first, first + len(weights), dtype=np.float32)
    for c, keys in enumerate((channels or CHANNELS).values()):
        for k in keys:
            if kd.key_blocks.get(k) is None:           # the truth would have it, the film not
                raise ValueError(f"the head has no shape key {k!r} to key the known weights on")
            fc = curves.new(f'key_blocks["{k}"].value')
            fc.keyframe_points.add(len(frames))
            fc.keyframe_points.foreach_set("co", np.c_[frames, weights[:, c]].astype(np.float32).ravel())
            fc.keyframe_points.foreach_set("interpolation", np.ones(len(frames), np.int32))
            fc.update()


TURN = (25.0, 15.0)
"""The head turn a film may add (degrees): yaw ±25° once over the clip and pitch ±15° twice, about the neck."""


def head_turn(n_frames: int, yaw: float = TURN[0], pitch: float = TURN[1]) -> np.ndarray:
    """(F, 2) yaw and pitch in degrees: a turn to each side and two nods, from and back to facing the camera."""
    t = np.linspace(0.0, 1.0, n_frames)
    return np.c_[yaw * np.sin(2 * np.pi * t), pitch * np.sin(4 * np.pi * t)]


def film(out: Path, n_frames: int = 150, size: int = 360, samples: int = 16, face: int | None = None,
         folder: Path | None = None, render: bool = True, turn: bool = False, still: bool = False,
         new_seed: bool = False, known: tuple | None = None):
    """Render the ICT head performing :func:`performance` into ``out`` (PNG frames ``ict_0001.png`` …).

    ``known``: another performance instead, (weights (F, C), {channel: scans}) (the extra channels' of
    ``scripts/extra_film.py``, for one).

    ``turn`` adds :func:`head_turn` about the neck (the head's pose changes, the camera stays);
    ``still`` keeps the face at rest (all weights 0), so that a turn is all there is; ``new_seed`` renders
    each frame with its own noise, as a camera's changes (by default one seed: the noise stays on the screen).

    The add-on must be importable as ``facedrive``; the current file is replaced. Returns (first frame's
    path, (F, 5) weights, (F, 15, 2) the fifteen points' true image positions in pixels (x right, y
    down; the scan shapes are linear, so each frame's face is the weights' sum), the scene's head).
    With ``render=False`` the scene is set up and nothing is rendered.
    """
    import bpy
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Vector

    from facedrive.facedrive_addon import sample

    ict = ICT(folder or REPO.parent / "shared" / "data" / "ict_facekit")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    channels = CHANNELS if known is None else known[1]
    head, points = add_ict_head(scene.collection, ict, face=face, keys=sorted({k for ks in channels.values() for k in ks}))
    # The nose tip 10 cm in front of the world origin, where the studio's camera looks.
    bpy.context.view_layer.update()
    nose = head.matrix_world @ Vector(points[-1])
    head.location = Vector((0.0, -0.10, 0.0)) - (nose - head.location)
    sample.add_studio(scene, size, size)
    scene.cycles.samples = samples
    scene.cycles.use_animated_seed = new_seed
    scene.render.fps = FPS
    scene.frame_start, scene.frame_end = 1, n_frames
    weights = (np.zeros((n_frames, len(CHANNELS))) if still else performance(n_frames)) if known is None \
        else np.asarray(known[0], dtype=np.float64)
    if len(weights) != n_frames:
        raise ValueError(f"the known performance has {len(weights)} frames, the film {n_frames}")
    key_weights(head, weights, channels=channels)
    if turn:
        # The neck: 1.2 eye distances behind the nose tip and 1.5 below it (the camera looks along +Y).
        from facedrive.facedrive_addon.core.points import index_of

        at = {k: head.matrix_world @ Vector(points[index_of(k)]) for k in ("N", "P9", "P10")}
        e = (at["P9"] - at["P10"]).length
        neck = bpy.data.objects.new("neck", None)
        scene.collection.objects.link(neck)
        neck.rotation_mode = "ZXY"
        neck.location = at["N"] + Vector((0.0, 1.2 * e, -1.5 * e))
        bpy.context.view_layer.update()
        head.parent = neck
        head.matrix_parent_inverse = neck.matrix_world.inverted()
        for f, (y, p) in enumerate(head_turn(n_frames), start=1):
            neck.rotation_euler = (math.radians(p), 0.0, math.radians(y))
            neck.keyframe_insert("rotation_euler", frame=f)
    scene.frame_set(1)
    bpy.context.view_layer.update()
    v = ict.neutral if face is None else ict.sampled_face(face)
    shapes = [sum(ict.expressions[k] for k in keys) for keys in channels.values()]
    truth = np.empty((n_frames, len(points), 2))
    for f, row in enumerate(weights):
        if turn:
            scene.frame_set(f + 1)
        m = head.matrix_world.copy()
        for j, p in enumerate(ict.points(v + sum(w * shape for w, shape in zip(row, shapes)))):
            co = world_to_camera_view(scene, scene.camera, m @ Vector(p))
            truth[f, j] = co.x * size, (1.0 - co.y) * size
    r = scene.render
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = "IMAGE"
    r.image_settings.file_format = "PNG"
    out.mkdir(parents=True, exist_ok=True)
    r.filepath = str(out / "ict_")
    scene.frame_set(1)
    if render:
        t0 = time.perf_counter()
        bpy.ops.render.render(animation=True)
        print(f"rendered {n_frames} frames of {size} px in {time.perf_counter() - t0:.0f} s")
    return out / "ict_0001.png", weights, truth, head


STRIP = {"rest": 0, "blink": 22, "jaw 0.8": 32, "smile, brows": 75, "wink": 134}
"""The frames (0-based, of the 150-frame performance) a strip shows."""


def strip(path: Path, first_frame: Path, truth: np.ndarray, tracked: np.ndarray, label: str = "",
          frames: dict | None = None) -> None:
    """A strip of ``frames`` (name → 0-based frame; default :data:`STRIP`'s), cropped to the face and
    doubled: the true points as green dots, the tracked ones as red circles."""
    import cv2

    tiles = []
    for name, f in (frames or STRIP).items():
        img = cv2.imread(str(first_frame.with_name(f"ict_{f + 1:04d}.png")))
        if img is None or f >= len(truth):
            continue
        img = cv2.resize(img, None, fx=2, fy=2, interpolation=cv2.INTER_CUBIC)
        for p in truth[f]:
            cv2.circle(img, (int(2 * p[0]), int(2 * p[1])), 3, (0, 220, 0), -1)
        for p in tracked[f]:
            if np.all(np.isfinite(p)):
                cv2.circle(img, (int(2 * p[0]), int(2 * p[1])), 5, (0, 0, 255), 1)
        lo = np.clip((truth[f].min(axis=0) - 25) * 2, 0, None).astype(int)
        hi = (truth[f].max(axis=0) + 25) * 2
        img = img[lo[1]:int(hi[1]), lo[0]:int(hi[0])].copy()
        cv2.putText(img, f"{label}: {name}" if not tiles and label else name, (6, 18), cv2.FONT_HERSHEY_SIMPLEX,
                    0.45, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(img)
    h = min(t.shape[0] for t in tiles)
    cv2.imwrite(str(path), np.hstack([t[:h] for t in tiles]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "out" / "ict_film"))
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--size", type=int, default=360)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--face", type=int, default=None, help="a sampled face's seed (default: ICT's neutral)")
    ap.add_argument("--turn", action="store_true", help="the head also turns ±25° and nods ±15° (head_turn)")
    ap.add_argument("--still", action="store_true", help="the face stays at rest (with --turn: a turn alone)")
    ap.add_argument("--new-seed", action="store_true", help="each frame's own render noise, as a camera's")
    ap.add_argument("--data", default=None, help="the ict_facekit folder (default: ../shared/data/ict_facekit)")
    args = ap.parse_args(argv)
    from _addon import import_addon

    import_addon()
    out = Path(args.out)
    path, weights, truth, _ = film(out, args.frames, args.size, args.samples, args.face,
                                   folder=Path(args.data) if args.data else None, turn=args.turn,
                                   still=args.still, new_seed=args.new_seed)
    frames = np.arange(1, len(weights) + 1)
    np.savetxt(out / "weights.csv", np.c_[frames, weights], delimiter=",",
               fmt=["%d"] + ["%.6f"] * 5, header="frame," + ",".join("fd_" + c for c in CHANNELS), comments="")
    from facedrive_addon.core import points as P

    np.savetxt(out / "true_points.csv", np.c_[frames, truth.reshape(len(truth), -1)], delimiter=",",
               fmt=["%d"] + ["%.3f"] * truth[0].size, comments="",
               header="frame," + ",".join(f"{p.id}_{a}" for p in P.POINTS for a in "xy"))
    print(f"wrote {path.parent}/ict_####.png, weights.csv, true_points.csv (pixels, x right, y down)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
