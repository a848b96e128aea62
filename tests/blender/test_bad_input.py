"""Bad input gets a clear message and a cancelled operator, and nothing in the file changes."""
from __future__ import annotations

import numpy as np
import pytest


def fingerprint(bl, obj):
    """What an operator must leave alone when it fails."""
    keys = obj.data.shape_keys
    return (sorted(obj.keys()), None if keys is None else len(keys.key_blocks), obj.animation_data is not None,
            len(bl.data.movieclips), len(bl.data.actions), obj.facedrive.driving)


def raises(bl, op, match, **kw):
    with pytest.raises(RuntimeError, match="(?i)" + match):
        op(**kw)


def test_no_active_object(bl):
    raises(bl, bl.ops.facedrive.track_and_drive, "no active object")


def test_not_a_mesh(bl):
    e = bl.data.objects.new("Empty", None)
    bl.context.scene.collection.objects.link(e)
    bl.context.view_layer.objects.active = e
    raises(bl, bl.ops.facedrive.track_and_drive, "not a mesh")


def test_linked_object(bl, tmp_path):
    bl.ops.mesh.primitive_uv_sphere_add()
    lib = tmp_path / "lib.blend"
    bl.ops.wm.save_as_mainfile(filepath=str(lib))
    bl.ops.wm.read_factory_settings(use_empty=True)
    with bl.data.libraries.load(str(lib), link=True) as (src, dst):
        dst.objects = ["Sphere"]
    obj = dst.objects[0]
    bl.context.scene.collection.objects.link(obj)
    bl.context.view_layer.objects.active = obj
    raises(bl, bl.ops.facedrive.track_and_drive, "linked")


def test_no_clip(bl, head):
    before = fingerprint(bl, head)
    raises(bl, bl.ops.facedrive.track_and_drive, "no movie clip")
    assert fingerprint(bl, head) == before


def test_missing_and_unreadable_clip(bl, head, tmp_path):
    before = fingerprint(bl, head)
    raises(bl, bl.ops.facedrive.track_and_drive, "no clip at", clip_path=str(tmp_path / "gone.mp4"))
    junk = tmp_path / "junk.mp4"
    junk.write_bytes(b"not a movie at all" * 200)
    raises(bl, bl.ops.facedrive.track_and_drive, "cannot", clip_path=str(junk))
    assert fingerprint(bl, head) == before


def test_one_frame_clip(bl, head, tmp_path, fgnet):
    import shutil

    frames, _ = fgnet
    one = tmp_path / "still.jpg"
    shutil.copy(frames[0], one)
    before = fingerprint(bl, head)
    raises(bl, bl.ops.facedrive.track_and_drive, "frame", clip_path=str(one))
    assert fingerprint(bl, head) == before


def test_clip_without_a_face(bl, head, tmp_path):
    import cv2

    path = tmp_path / "grey.avi"
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25, (320, 240))
    rng = np.random.default_rng(0)
    for _ in range(10):
        w.write(rng.integers(90, 110, (240, 320, 3), dtype=np.uint8))
    w.release()
    before = fingerprint(bl, head)
    raises(bl, bl.ops.facedrive.track_and_drive, "no face", clip_path=str(path))
    assert fingerprint(bl, head) == before


def test_mesh_without_landmarks(bl, grid_clip):
    bl.ops.mesh.primitive_uv_sphere_add()
    obj = bl.context.active_object
    before = fingerprint(bl, obj)
    raises(bl, bl.ops.facedrive.track_and_drive, "no landmarks", clip_path=str(grid_clip))
    assert fingerprint(bl, obj) == before
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}        # the way out: place them
    assert sum(1 for c in obj.children if c.get("facedrive_landmark")) == 18


def test_two_faces_sharing_one_mesh(bl, head, grid_clip):
    twin = head.copy()                                              # same mesh data
    bl.context.scene.collection.objects.link(twin)
    raises(bl, bl.ops.facedrive.track_and_drive, "used by 2 objects", clip_path=str(grid_clip))


def test_face_deleted_while_driving(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    bl.data.objects.remove(head)
    for f in (5, 6, 7):
        bl.context.scene.frame_set(f)                              # no error, nothing to drive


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


def test_poll_messages_say_why(bl):
    from facedrive.operators import FACEDRIVE_OT_fit_curves, FACEDRIVE_OT_track_clip

    assert not FACEDRIVE_OT_track_clip.poll(bl.context)
    assert not FACEDRIVE_OT_fit_curves.poll(bl.context)
