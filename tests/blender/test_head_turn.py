"""A rendered head that only turns (issue 18): the sample head, neutral, turned by up to ±25° and nodded
by up to ±15° about its neck in front of the camera, rendered, tracked from the first frame's points, and
driven with Head Motion on the calibrated scale. The curves stay near 0 and the face object turns as the
rendered head did.

Bounds at the issue's goals: every curve below 0.1, the recovered rotation within 2° of the truth.
"""
from __future__ import annotations

import numpy as np
import pytest

FRAMES, SIZE = 50, 240
YAW, PITCH = 25.0, 15.0


def _truth(n=FRAMES):
    t = np.linspace(0.0, 1.0, n)
    return YAW * np.sin(2 * np.pi * t), PITCH * np.sin(4 * np.pi * t)


@pytest.mark.xfail(strict=True, reason="issue 15 open: the tracker lets the points slide in the turns: the pose "
                   "from the tracked points is 8.6° off (median; 12.5° worst), the curves reach 0.24-0.97; "
                   "from this clip's true points the pinhole pose is within 0.5° (bench/bench_turn.py measures the "
                   "same on ICT faces)")
def test_a_rendered_head_that_only_turns_moves_no_curve_and_turns_the_object(bl, tmp_path):
    from bpy_extras.object_utils import world_to_camera_view
    from mathutils import Euler, Vector

    from facedrive.facedrive_addon import rig_io, sample
    from facedrive.facedrive_addon.core import points as P

    bl.ops.wm.read_factory_settings(use_empty=True)
    scene = bl.context.scene
    head = sample.add_sample_head(scene.collection)
    sample.add_studio(scene, SIZE, SIZE)
    scene.cycles.samples = 8
    scene.render.fps = 25
    scene.frame_start, scene.frame_end = 1, FRAMES
    landmarks = rig_io.landmarks_of(head)
    # The neck: 1.2 eye distances behind the nose tip and 1.5 below it, in the head's own frame.
    nose = head.matrix_world @ Vector(landmarks["N"])
    e = (Vector(landmarks["P9"]) - Vector(landmarks["P10"])).length * head.matrix_world.to_scale()[0]
    neck = bl.data.objects.new("neck", None)
    scene.collection.objects.link(neck)
    neck.location = nose + Vector((0.0, 1.2 * e, -1.5 * e))
    bl.context.view_layer.update()
    head.parent = neck
    head.matrix_parent_inverse = neck.matrix_world.inverted()
    yaw, pitch = _truth()
    for f, (y, p) in enumerate(zip(yaw, pitch), start=1):
        neck.rotation_euler = Euler((np.radians(p), 0.0, np.radians(y)), "ZXY")
        neck.keyframe_insert("rotation_euler", frame=f)
    truth = []
    for f in range(1, FRAMES + 1):
        scene.frame_set(f)
        truth.append(np.array(head.matrix_world.to_3x3()))

    r = scene.render
    if hasattr(r.image_settings, "media_type"):
        r.image_settings.media_type = "IMAGE"
    r.image_settings.file_format = "PNG"
    r.filepath = str(tmp_path / "turn_")
    bl.ops.render.render(animation=True)
    # The head at rest again (the turn lives in the video only), the clip with the first frame's points.
    neck.animation_data_clear()
    neck.rotation_euler = (0.0, 0.0, 0.0)
    scene.frame_set(1)
    rest = np.array(head.matrix_world.to_3x3())
    clip = bl.data.movieclips.load(str(tmp_path / "turn_0001.png"))
    scene.active_clip = clip
    # The camera as a careful user sets it in the Clip Editor (Track ▸ Camera): the lens it was filmed with.
    clip.tracking.camera.sensor_width = scene.camera.data.sensor_width
    clip.tracking.camera.focal_length = scene.camera.data.lens
    for p in P.POINTS:
        t = clip.tracking.tracks.new(name=P.track_name(p), frame=1)
        co = world_to_camera_view(scene, scene.camera, head.matrix_world @ Vector(landmarks[p.id]))
        t.markers.find_frame(1).co = (co.x, co.y)
    scene.facedrive.curve_scale = "CALIBRATED"
    scene.facedrive.head_motion = True
    bl.context.view_layer.objects.active = head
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
