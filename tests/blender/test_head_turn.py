"""A rendered head that only turns (issue 18): the sample head, neutral, turned by up to ±25° and nodded
by up to ±15° about its neck in front of the camera, rendered, tracked from the first frame's points, and
driven with Head Motion on the calibrated scale. The curves stay near 0 and the face object turns as the
rendered head did.

Bounds at the issue's goals: every curve below 0.1, the recovered rotation within 2° of the truth. Then
ICT-FaceKit's neutral head doing the same (bench/bench_turn.py's film), whose eyes Turning Head must read
open through the turns.
"""
from __future__ import annotations

import numpy as np
import pytest

FRAMES, SIZE = 50, 240
YAW, PITCH = 25.0, 15.0


def _truth(n=FRAMES):
    t = np.linspace(0.0, 1.0, n)
    return YAW * np.sin(2 * np.pi * t), PITCH * np.sin(4 * np.pi * t)


@pytest.fixture(scope="module")
def turn_film(addon, tmp_path_factory):
    """The film rendered once, saved as a .blend with the head at rest again (the turn lives in the video
    only) and the clip carrying the first frame's points: (its path, the head's true rotation per frame,
    the landmarks' true places per frame in the clip's normalised coordinates)."""
    import bpy
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Euler, Vector

    from facedrive.facedrive_addon import rig_io, sample
    from facedrive.facedrive_addon.core import points as P

    tmp_path = tmp_path_factory.mktemp("turn")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    head = sample.add_sample_head(scene.collection)
    sample.add_studio(scene, SIZE, SIZE)
    scene.cycles.samples = 8
    scene.render.fps = 25
    scene.frame_start, scene.frame_end = 1, FRAMES
    landmarks = rig_io.landmarks_of(head)
    # The neck: 1.2 eye distances behind the nose tip and 1.5 below it, in the head's own frame.
    nose = head.matrix_world @ Vector(landmarks["N"])
    e = (Vector(landmarks["P9"]) - Vector(landmarks["P10"])).length * head.matrix_world.to_scale()[0]
    neck = bpy.data.objects.new("neck", None)
    scene.collection.objects.link(neck)
    neck.location = nose + Vector((0.0, 1.2 * e, -1.5 * e))
    bpy.context.view_layer.update()
    head.parent = neck
    head.matrix_parent_inverse = neck.matrix_world.inverted()
    yaw, pitch = _truth()
    for f, (y, p) in enumerate(zip(yaw, pitch), start=1):
        neck.rotation_euler = Euler((np.radians(p), 0.0, np.radians(y)), "ZXY")
        neck.keyframe_insert("rotation_euler", frame=f)
    truth, seen = [], []
    for f in range(1, FRAMES + 1):
        scene.frame_set(f)
        truth.append(np.array(head.matrix_world.to_3x3()))
        seen.append([tuple(world_to_camera_view(scene, scene.camera, head.matrix_world @ Vector(landmarks[p.id])))[:2]
                     for p in P.POINTS])

    r = scene.render
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = "IMAGE"
    r.image_settings.file_format = "PNG"
    r.filepath = str(tmp_path / "turn_")
    bpy.ops.render.render(animation=True)
    neck.animation_data_clear()
    neck.rotation_euler = (0.0, 0.0, 0.0)
    scene.frame_set(1)
    clip = bpy.data.movieclips.load(str(tmp_path / "turn_0001.png"))
    scene.active_clip = clip
    # The camera as a careful user sets it in the Clip Editor (Track ▸ Camera): the lens it was filmed with.
    clip.tracking.camera.sensor_width = scene.camera.data.sensor_width
    clip.tracking.camera.focal_length = scene.camera.data.lens
    for p, co in zip(P.POINTS, seen[0]):
        t = clip.tracking.tracks.new(name=P.track_name(p), frame=1)
        t.markers.find_frame(1).co = co
    scene.facedrive.curve_scale = "CALIBRATED"
    scene.facedrive.head_motion = True
    path = tmp_path / "turn.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path, truth, np.array(seen)


def _open(bl, path, head_model):
    bl.ops.wm.open_mainfile(filepath=str(path))
    scene = bl.context.scene
    scene.facedrive.head_model = head_model
    head = bl.data.objects["FaceDrive head"]
    bl.context.view_layer.objects.active = head
    return scene, head


NOT_MET = {
    "IMAGE": "issue 15 open: the tracker lets the points slide in the turns: the pose from the tracked points is "
             "8.6-13.5° off (median; 12.5-20.7° worst), the curves reach 0.24-0.98; from this clip's true points the "
             "pinhole pose is within 0.5° (bench/bench_turn.py measures the same on ICT faces)",
    "TURNING": "issue 15 open: with the head followed as a face turning in 3D the points still lag the turns (the "
               "nose tip by about 0.05 eye distances at 25°, its flow and the helpers' follow the shading as much as "
               "the skin): the pose 7.4° off (median; 13.9° worst), the face and brow curves up to 0.40",
}


@pytest.mark.parametrize("head_model", [pytest.param(m, marks=pytest.mark.xfail(strict=True, reason=NOT_MET[m]))
                                        for m in ("IMAGE", "TURNING")])
def test_a_rendered_head_that_only_turns_moves_no_curve_and_turns_the_object(bl, turn_film, head_model):
    path, truth, _ = turn_film
    scene, head = _open(bl, path, head_model)
    rest = np.array(head.matrix_world.to_3x3())
    assert bl.ops.facedrive.track_and_drive() == {"FINISHED"}
    props = ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")
    curves, errors = [], []
    for f in range(1, FRAMES + 1):
        scene.frame_set(f)
        curves.append([head[p] for p in props])
        est = np.array(head.matrix_world.to_3x3()) @ np.linalg.inv(rest)
        want = truth[f - 1] @ np.linalg.inv(truth[0])
        d = est.T @ want
        errors.append(np.degrees(np.arccos(np.clip((np.trace(d) - 1) / 2, -1.0, 1.0))))
    curves, errors = np.array(curves), np.array(errors)
    note = (f"curves max {np.round(curves.max(axis=0), 3).tolist()}; rotation error median "
            f"{np.median(errors):.2f}°, worst {errors.max():.2f}°")
    print(note)
    assert errors.max() <= 2.0, note
    assert curves.max() < 0.1, note


def _tracked(clip):
    """(F, 15, 2) the markers the tracker wrote, in the clip's normalised coordinates."""
    from facedrive.facedrive_addon.core import points as P

    tracks = clip.tracking.tracks
    return np.array([[tuple(tracks[P.track_name(p)].markers.find_frame(f).co) for p in P.POINTS]
                     for f in range(1, FRAMES + 1)])


def test_the_turning_head_model_keeps_the_points_nearer_a_turning_head(bl, turn_film):
    """The Head Model setting reaches the tracker, and its Turning Head follows this turning head more closely
    than the image plane's map does (median NME over the film against the landmarks' true places)."""
    from facedrive.facedrive_addon.core import points as P

    path, _, seen = turn_film
    e = np.linalg.norm(seen[:, P.index_of("P9")] - seen[:, P.index_of("P10")], axis=1)
    nme = {}
    for model in ("IMAGE", "TURNING"):
        runs = []
        for start in range(3):              # the first frame's markers as placed, then moved by 0.3 px
            scene, _ = _open(bl, path, model)
            if start:
                moved = np.random.default_rng(start).normal(0.0, 0.3 / SIZE, (P.N_POINTS, 2))
                for p, d in zip(P.POINTS, moved):
                    m = scene.active_clip.tracking.tracks[P.track_name(p)].markers.find_frame(1)
                    m.co = (m.co[0] + d[0], m.co[1] + d[1])
            assert bl.ops.facedrive.track_clip() == {"FINISHED"}
            err = np.linalg.norm(_tracked(scene.active_clip) - seen, axis=2).mean(axis=1) / e
            runs.append(float(np.median(err)))
        nme[model] = runs
    print(nme)
    assert np.median(nme["TURNING"]) < np.median(nme["IMAGE"]), nme


def _warnings(clip, scene):
    from facedrive.facedrive_addon import workflow

    job = workflow.TrackJob(clip, settings=workflow.tracker_settings(scene))
    assert job.advance()
    return job.check(scene.facedrive.max_lost)


def test_the_report_suggests_the_turning_head_where_the_head_turns(bl, turn_film, grid_clip):
    """Tracked with the image plane's map, a clip whose head turns by 25° says that Turning Head may follow
    it better; the same clip tracked with it, and a speaker facing the camera (GRID), say nothing of it."""
    path, _, _ = turn_film
    scene, _ = _open(bl, path, "IMAGE")
    assert any("Turning Head" in w for w in _warnings(scene.active_clip, scene))
    scene, _ = _open(bl, path, "TURNING")
    assert not any("Turning Head" in w for w in _warnings(scene.active_clip, scene))
    bl.ops.wm.read_factory_settings(use_empty=True)
    scene = bl.context.scene
    scene.active_clip = bl.data.movieclips.load(str(grid_clip))
    assert not any("Turning Head" in w for w in _warnings(scene.active_clip, scene))


@pytest.fixture(scope="module")
def ict_turn_film(addon, shared_data, tmp_path_factory):
    """ICT-FaceKit's neutral head, still-faced, turning ±25° and nodding ±15° (scripts/film_ict.py --turn
    --still, as bench/bench_turn.py renders it): (first frame's path, the fifteen points' true places (F, 15, 2)
    in pixels)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
    from film_ict import film

    first, _, truth, _ = film(tmp_path_factory.mktemp("ict_turn"), FRAMES, SIZE, 8, folder=shared_data / "ict_facekit",
                              turn=True, still=True)
    return first, truth


def _half_shut(first, truth, settings, starts=3) -> list[int]:
    """Per start (the true first-frame points, then moved by 0.3 px): the frames in which either tracked lid
    opening is under half the true one (the eyes never close in the film)."""
    from facedrive.facedrive_addon.core import points as P
    from facedrive.facedrive_addon.core.tracking import track_clip
    from facedrive.facedrive_addon.core.video import open_source

    pairs = [(P.index_of(u), P.index_of(l)) for u, l in (("P5", "P7"), ("P6", "P8"))]
    out = []
    for start in range(starts):
        init = truth[0] + (np.random.default_rng(start).normal(0.0, 0.3, truth[0].shape) if start else 0.0)
        pts = track_clip(open_source(first), init, settings=settings).points
        share = np.stack([np.linalg.norm(pts[:, i] - pts[:, j], axis=1) / np.linalg.norm(truth[:, i] - truth[:, j], axis=1)
                          for i, j in pairs])
        out.append(int((share.min(axis=0) < 0.5).sum()))
    return out


def test_open_eyes_of_a_turning_head_are_read_open(ict_turn_film):
    """The eyes stay open through the turns. At the widest turns the far eye's lower lid margin, foreshortened,
    matches its upper lid's own rows as well as the lid's closing would, and the upper lid was put there for
    several frames (the eye curve reading 0.75-1.0, bench/bench_turn.py). With the open eye's check
    (TrackerSettings.open_eye_min: an upper lid stays above the open eye while the eye is seen open) Turning
    Head reads fewer frames with an eye half shut (its lids less than half as far apart as the true ones)
    than without it, over three starts."""
    from facedrive.facedrive_addon.core.tracking import TrackerSettings

    first, truth = ict_turn_film
    checked = _half_shut(first, truth, TrackerSettings(head_model="turning"))
    unchecked = _half_shut(first, truth, TrackerSettings(head_model="turning", open_eye_min=1.0))
    print({"checked": checked, "unchecked": unchecked})
    assert sum(checked) < sum(unchecked), (checked, unchecked)
