"""The operators on the bpy module: Track & Drive, track + fit, the handler's guarantees, bake, clear."""
from __future__ import annotations

import numpy as np
import pytest

from tests.blender.conftest import key_co, vertex_co

CURVE_PROPS = ("fd_mouth", "fd_eye_l", "fd_eye_r", "fd_face", "fd_brow")


def drive_grid(bl, head, grid_clip):
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    return bl.context.scene


def test_track_and_drive_makes_native_data(bl, head, grid_clip):
    scene = drive_grid(bl, head, grid_clip)
    clip = scene.active_clip
    assert clip is not None and clip.frame_duration == 75
    names = sorted(t.name for t in clip.tracking.tracks)
    assert len(names) == 15 and "P1 upper lip" in names and "N nose tip" in names
    for t in clip.tracking.tracks:
        assert len(t.markers) == 75
        assert t.markers.find_frame(1, exact=True).is_keyed           # the initialisation
        assert not t.markers.find_frame(40, exact=True).is_keyed      # tracked
    from facedrive.facedrive_addon import fcurves

    act = fcurves.fit_action(head)
    paths = {fc.data_path for fc in fcurves.action_fcurves(act)}
    for p in CURVE_PROPS:
        assert f'["{p}"]' in paths and f'["{p}_raw"]' in paths
    fc = next(fc for fc in fcurves.action_fcurves(act) if fc.data_path == '["fd_mouth"]')
    assert len(fc.keyframe_points) == 75
    import json

    from facedrive.facedrive_addon.core.fitting import CurveFit

    fit = CurveFit.from_dict(json.loads(head["fd_fit"]))
    # 75 frames: the paper's polynomial, except that it flattens this speaker's quick openings and blink,
    # which the smoothing spline keeps (and the fit says so).
    assert fit.mode == "SPLINE" and "keeps the peaks" in fit.reason
    assert len(head["fd_coefficients"]) == np.asarray(fit.coefficients).size
    assert head.facedrive.driving and head.data.shape_keys.key_blocks["FaceDrive"].value == 1.0
    assert (scene.frame_start, scene.frame_end) == (1, 75)
    values = []
    for f in range(1, 76, 5):
        scene.frame_set(f)
        values.append([head[p] for p in CURVE_PROPS])
    values = np.array(values)
    assert values.min() >= 0 and values.max() <= 1
    # The calibrated scale (the default): the speaker's jaw moves a part of a full opening, the brows of a
    # frontal speaker hardly move, and the report says which scale the curves are on.
    assert values[:, 0].max() > 0.1 and values[:, 4].max() < 0.3, values.max(axis=0)
    assert "calibrated scale" in head.facedrive.details


def test_the_papers_clip_maximum_scale_stays_selectable(bl, head, grid_clip):
    """The paper's method whole: its per-clip scale, from its neutral, the first frame."""
    bl.context.scene.facedrive.curve_scale = "CLIP_MAX"
    bl.context.scene.facedrive.neutral_mode = "FRAME"
    bl.context.scene.facedrive.neutral_offset = 0
    scene = drive_grid(bl, head, grid_clip)
    raw = []
    for f in range(1, 76):
        scene.frame_set(f)
        raw.append([head[p + "_raw"] for p in CURVE_PROPS])
    top = np.max(raw, axis=0)
    assert np.allclose(top[:3], 1.0)                              # B / max B: each opening reaches 1
    assert top[3:].min() > 0.8      # face and brow: means of points that each reach 1 (calibrated: < 0.3)
    assert "the paper's scale" in head.facedrive.details


def test_track_then_fit_step_by_step(bl, head, grid_clip):
    clip = bl.data.movieclips.load(str(grid_clip))
    bl.context.scene.active_clip = clip
    assert bl.ops.facedrive.track_clip() == {"FINISHED"}
    assert len(clip.tracking.tracks) == 15
    assert bl.ops.facedrive.fit_curves() == {"FINISHED"}
    assert "fd_mouth" in head.keys() and not head.facedrive.driving
    assert bl.ops.facedrive.drive() == {"FINISHED"} and head.facedrive.driving


def test_first_frame_markers_placed_by_hand_are_kept_and_the_rest_found(bl, head, grid_clip):
    """Two markers placed by hand on the first frame (the eye corners, where the detector would have
    guessed): Track Clip keeps them where they were put, finds the other thirteen, and says which."""
    import cv2

    from facedrive.facedrive_addon import workflow
    from facedrive.facedrive_addon.core import points as P
    from facedrive.facedrive_addon.core.detect import detect_points

    clip = bl.data.movieclips.load(str(grid_clip))
    scene = bl.context.scene
    scene.active_clip = clip
    w, h = clip.size
    cap = cv2.VideoCapture(str(grid_clip))
    ok, first = cap.read()
    cap.release()
    assert ok
    guess = detect_points(first).points
    placed = {}
    for pid in ("P9", "P10"):
        x, y = guess[P.index_of(pid)] + (1.5, -1.0)             # the user's own placement, not the guess
        track = clip.tracking.tracks.new(name=P.track_name(P.POINTS[P.index_of(pid)]), frame=1)
        track.markers.find_frame(1).co = (x / w, 1.0 - y / h)
        placed[pid] = (x / w, 1.0 - y / h)
    summary = workflow.track_clip(clip, scene)
    assert "placed automatically on the first frame: all but P9, P10" in summary, summary
    assert len(clip.tracking.tracks) == 15
    for pid, co in placed.items():
        track = next(t for t in clip.tracking.tracks if t.name == P.track_name(P.POINTS[P.index_of(pid)]))
        assert tuple(track.markers.find_frame(1, exact=True).co) == pytest.approx(co, abs=1e-6)


def test_retracking_keeps_hand_placed_markers(bl, head, grid_clip):
    scene = drive_grid(bl, head, grid_clip)
    clip = scene.active_clip
    track = next(t for t in clip.tracking.tracks if t.name.startswith("P2 "))
    m = track.markers.find_frame(30, exact=True)
    moved = (m.co[0] + 0.01, m.co[1] - 0.01)
    m.co = moved
    m.is_keyed = True                                   # what a hand move in the Clip Editor does
    assert bl.ops.facedrive.track_clip() == {"FINISHED"}
    m = track.markers.find_frame(30, exact=True)
    assert m.is_keyed and tuple(m.co) == pytest.approx(moved)


def test_deformation_is_a_pure_function_of_the_frame(bl, head, grid_clip):
    scene = drive_grid(bl, head, grid_clip)
    kb = head.data.shape_keys.key_blocks[head.facedrive.drive_key]
    for f in range(1, 41):
        scene.frame_set(f)
    played = key_co(kb).copy()
    scene.frame_set(70)
    scene.frame_set(40)
    assert np.array_equal(key_co(kb), played)
    assert np.abs(played - key_co(head.data.shape_keys.key_blocks["Basis"])).max() > 1e-3


def test_rest_shape_is_never_written(bl, head, grid_clip, tmp_path, addon):
    before = vertex_co(head.data).copy()
    scene = drive_grid(bl, head, grid_clip)
    name = head.name
    basis = lambda: key_co(bl.data.objects[name].data.shape_keys.key_blocks["Basis"])   # noqa: E731
    for f in (5, 30, 60, 12):
        scene.frame_set(f)
    assert np.array_equal(basis(), before) and np.array_equal(vertex_co(head.data), before)
    path = tmp_path / "driven.blend"
    bl.ops.wm.save_as_mainfile(filepath=str(path))
    bl.ops.wm.open_mainfile(filepath=str(path))
    obj = bl.data.objects["FaceDrive head"]
    assert obj.facedrive.driving
    bl.context.scene.frame_set(33)
    assert np.array_equal(basis(), before)
    addon.unregister()
    addon.register()
    bl.context.scene.frame_set(34)
    assert np.array_equal(basis(), before)
    bl.ops.ed.undo_push(message="before clear")
    bl.context.view_layer.objects.active = obj
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    assert obj.data.shape_keys is None
    assert np.array_equal(vertex_co(obj.data), before)
    # What FaceDrive made is gone; the landmarks that came with the sample head stay with it.
    assert [k for k in obj.keys() if k.startswith(("fd_", "facedrive_"))] == ["facedrive_landmarks"]


def test_save_and_reload_drives_the_same(bl, head, grid_clip, tmp_path):
    scene = drive_grid(bl, head, grid_clip)
    scene.frame_set(25)
    want = key_co(head.data.shape_keys.key_blocks["FaceDrive"]).copy()
    path = tmp_path / "s.blend"
    bl.ops.wm.save_as_mainfile(filepath=str(path))
    bl.ops.wm.read_factory_settings(use_empty=True)
    bl.ops.wm.open_mainfile(filepath=str(path))
    scene = bl.context.scene
    scene.frame_set(3)
    scene.frame_set(25)
    got = key_co(bl.data.objects["FaceDrive head"].data.shape_keys.key_blocks["FaceDrive"])
    np.testing.assert_allclose(got, want, atol=1e-7)


def test_hand_override_the_animators_way_changes_only_the_frames_it_covers(bl, head, grid_clip):
    """The README's recipe, done as an animator does it: I over the property (``keyframe_insert``) and
    the Graph Editor's Insert Keyframe, each at the value shown; then a new value keyed between."""
    scene = drive_grid(bl, head, grid_clip)
    kb = head.data.shape_keys.key_blocks[head.facedrive.drive_key]
    base, mouth = {}, {}
    for f in range(1, 76):
        scene.frame_set(f)
        base[f], mouth[f] = key_co(kb).copy(), head["fd_mouth"]
    assert head.animation_data.action_blend_type == "ADD"
    scene.frame_set(30)
    head.keyframe_insert('["fd_mouth"]', frame=30)                 # I over fd_mouth, as it is
    window = bl.context.window_manager.windows[0]
    area = window.screen.areas[0]
    area.type = "GRAPH_EDITOR"
    region = next(r for r in area.regions if r.type == "WINDOW")
    head.select_set(True)
    scene.frame_set(50)
    with bl.context.temp_override(window=window, area=area, region=region):
        assert bl.ops.graph.keyframe_insert(type="ALL") == {"FINISHED"}    # the Graph Editor's Insert Keyframe
    scene.frame_set(40)
    head["fd_mouth"] = 0.4                                          # the value wanted there, keyed
    head.keyframe_insert('["fd_mouth"]', frame=40)
    changed = []
    for f in range(1, 76):
        scene.frame_set(f)
        if not np.array_equal(key_co(kb), base[f]):
            changed.append(f)
        if f <= 30 or f >= 50:
            assert head["fd_mouth"] == pytest.approx(mouth[f], abs=1e-6), f
    scene.frame_set(40)
    assert head["fd_mouth"] == pytest.approx(0.4, abs=1e-6)
    assert changed and min(changed) > 30 and max(changed) < 50 and 40 in changed


def test_an_exception_is_reported_once_and_stops_that_object(bl, head, grid_clip, capfd):
    scene = drive_grid(bl, head, grid_clip)
    head.shape_key_remove(head.data.shape_keys.key_blocks["FaceDrive"])   # break it
    for f in (10, 11, 12, 13):
        scene.frame_set(f)
    err = capfd.readouterr().err
    assert err.count("FaceDrive: stopped driving 'FaceDrive head'") == 1
    assert not head.facedrive.driving and "FaceDrive" in head.facedrive.error


def test_bake_plays_without_the_addon(bl, head, grid_clip, addon):
    scene = drive_grid(bl, head, grid_clip)
    drv_frames = {}
    for f in (10, 35, 60):
        scene.frame_set(f)
        drv_frames[f] = key_co(head.data.shape_keys.key_blocks["FaceDrive"]).copy()
    assert bl.ops.facedrive.bake() == {"FINISHED"}
    assert not head.facedrive.driving
    addon.unregister()
    try:
        for f, want in drv_frames.items():
            scene.frame_set(f)
            ev = head.evaluated_get(bl.context.evaluated_depsgraph_get())
            got = vertex_co(ev.data)
            assert np.abs(got - want).max() < 1e-5, f
    finally:
        addon.register()


def test_rendered_animation_shows_the_driven_face(bl, head, grid_clip, tmp_path):
    """A render evaluates animation on its own copies: the handler must read those, not the originals."""
    import cv2

    scene = drive_grid(bl, head, grid_clip)
    from facedrive.facedrive_addon.sample import add_studio

    add_studio(scene, 96, 96)
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.frame_start, scene.frame_end = 18, 21
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(tmp_path / "anim_")
    bl.ops.render.render(animation=True)
    for f in (18, 21):
        scene.frame_set(f)
        scene.render.filepath = str(tmp_path / f"still_{f}.png")
        bl.ops.render.render(write_still=True)
        anim = cv2.imread(str(tmp_path / f"anim_{f:04d}.png")).astype(float)
        still = cv2.imread(str(tmp_path / f"still_{f}.png")).astype(float)
        assert np.abs(anim - still).mean() < 0.05, f
    a, b = (cv2.imread(str(tmp_path / f"anim_{f:04d}.png")).astype(float) for f in (18, 21))
    assert np.abs(a - b).mean() > 0.05                  # and the face did move between them


def test_jaw_modes(bl, head, grid_clip):
    scene = drive_grid(bl, head, grid_clip)
    kb = head.data.shape_keys.key_blocks["FaceDrive"]
    shapes = {}
    for mode in ("AMPLITUDE", "OPENING", "CURVE", "CONTINUOUS"):
        head.facedrive.jaw_mode = mode
        scene.frame_set(30)
        shapes[mode] = key_co(kb).copy()
        scene.frame_set(60)
        scene.frame_set(30)
        assert np.array_equal(key_co(kb), shapes[mode]), mode            # still a function of the frame
    from facedrive.facedrive_addon import fcurves

    head.facedrive.jaw_mode = "CURVE"
    assert any(fc.data_path == '["fd_crank"]' for fc in fcurves.action_fcurves(fcurves.fit_action(head)))
    assert not np.array_equal(shapes["AMPLITUDE"], shapes["CONTINUOUS"])
    assert not np.array_equal(shapes["AMPLITUDE"], shapes["CURVE"])
    assert not np.array_equal(shapes["AMPLITUDE"], shapes["OPENING"])
    head.facedrive.jaw_mode = "OPENING"
    assert not any(fc.data_path == '["fd_crank"]' for fc in fcurves.action_fcurves(fcurves.fit_action(head)))
    head.facedrive.jaw_mode = "AMPLITUDE"
    assert not any(fc.data_path == '["fd_crank"]' for fc in fcurves.action_fcurves(fcurves.fit_action(head)))


def test_muscle_overlay_lines_follow_the_rig(bl, head):
    from facedrive.facedrive_addon import overlay, workflow

    workflow.setup_rig(head)
    lines = overlay.muscle_lines(head)
    groups = {g for g, _ in lines}
    assert groups == {"cheek", "mouth", "brow"}
    n = sum(len(p) for _, p in lines)
    assert n > 2 * 20 and all(np.all(np.isfinite(p)) for _, p in lines)
    head.location = (1.0, 0.0, 0.0)
    bl.context.view_layer.update()
    moved = overlay.muscle_lines(head)
    assert np.allclose(moved[0][1][:, 0] - lines[0][1][:, 0], 1.0, atol=1e-5)     # world space


def test_a_face_with_its_own_shape_keys_modifier_and_transform(bl, head, grid_clip):
    """The user's shape keys stay as they were, a modifier still applies, and Clear leaves them."""
    head.shape_key_add(name="Basis", from_mix=False)
    mine = head.shape_key_add(name="my smile", from_mix=False)
    co = key_co(mine)
    co[:, 2] += 0.001
    mine.data.foreach_set("co", co.ravel())
    mine.value = 0.3
    head.modifiers.new("Subdivision", "SUBSURF").levels = 1
    head.scale = (2.0, 2.0, 2.0)
    head.rotation_euler = (0.0, 0.0, 0.4)
    before_mine = key_co(mine).copy()
    before_basis = key_co(head.data.shape_keys.key_blocks["Basis"]).copy()
    scene = drive_grid(bl, head, grid_clip)
    keys = head.data.shape_keys.key_blocks
    assert [k.name for k in keys][:2] == ["Basis", "my smile"] and "FaceDrive" in keys
    scene.frame_set(20)
    ev = head.evaluated_get(bl.context.evaluated_depsgraph_get())
    assert len(ev.data.vertices) > len(head.data.vertices)              # the modifier still applies
    assert np.array_equal(key_co(keys["my smile"]), before_mine) and keys["my smile"].value == pytest.approx(0.3)
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    keys = head.data.shape_keys.key_blocks
    assert [k.name for k in keys] == ["Basis", "my smile"]
    assert np.array_equal(key_co(keys["Basis"]), before_basis)


def test_jaw_modes_keep_their_stored_numbers(bl, head, tmp_path):
    """Files store an enum's number: a mode added later must not renumber the others."""
    items = bl.types.Object.bl_rna.properties["facedrive"].fixed_type.properties["jaw_mode"].enum_items
    assert {i.identifier: i.value for i in items} == {"AMPLITUDE": 0, "CONTINUOUS": 1, "CURVE": 2, "OPENING": 3}
    path = tmp_path / "modes.blend"
    for mode in ("OPENING", "CONTINUOUS", "CURVE", "AMPLITUDE"):
        bl.data.objects["FaceDrive head"].facedrive.jaw_mode = mode
        bl.ops.wm.save_as_mainfile(filepath=str(path))
        bl.ops.wm.open_mainfile(filepath=str(path))
        assert bl.data.objects["FaceDrive head"].facedrive.jaw_mode == mode


def test_the_sample_scene_opens_its_jaw_as_the_video(bl):
    from pathlib import Path

    bl.ops.wm.open_mainfile(filepath=str(Path(__file__).resolve().parents[2] / "sample_blends" / "sample_head.blend"))
    assert bl.data.objects["FaceDrive head"].facedrive.jaw_mode == "OPENING"


def test_loose_parts_are_left_out_without_a_vertex_group(bl, head):
    """Without "FaceDrive exclude" the rig finds the teeth and mouth (loose parts inside the head) itself,
    says so, and rigs the face as it does with the group."""
    from facedrive.facedrive_addon import rig_io

    assert bl.ops.facedrive.setup_rig() == {"FINISHED"}
    with_group = rig_io.driver_for(head).touched.copy()
    head.vertex_groups.remove(head.vertex_groups["FaceDrive exclude"])
    rig_io.forget(head)
    assert bl.ops.facedrive.setup_rig() == {"FINISHED"}
    assert "21 loose part(s) inside the head (526 vertices" in head.facedrive.status
    assert np.array_equal(rig_io.driver_for(head).touched, with_group)


def test_per_curve_gain_and_dead_zone_reach_the_fit(bl, head, grid_clip):
    s = bl.context.scene.facedrive
    s.gain[4] = 0.0                                   # no brows
    s.dead_zone[0] = 0.9                              # the speaker's jaw never opens past 90% of a full opening
    scene = drive_grid(bl, head, grid_clip)
    got = []
    for f in range(1, 76):
        scene.frame_set(f)
        got.append([head["fd_mouth_raw"], head["fd_brow_raw"], head["fd_eye_r_raw"]])
    got = np.array(got)
    assert np.all(got[:, :2] == 0.0) and got[:, 2].max() > 0.5     # the others as they were (the blink)


def test_head_motion_turns_the_object_and_clear_puts_it_back(bl, head, grid_clip):
    """Head Motion on an object that an importer left turned (90° about X, quaternion mode): the fit's
    action carries its location and rotation, the object moves with the speaker's head about where it
    stood, a second Track & Drive starts from the same place (not from a frame of the first one's
    motion), and Clear puts the object's own transform back exactly."""
    from mathutils import Quaternion

    from facedrive.facedrive_addon import fcurves

    head.rotation_mode = "QUATERNION"
    head.rotation_quaternion = Quaternion((1.0, 0.0, 0.0), np.radians(90.0))
    head.location = (0.3, -0.2, 0.1)
    before = np.array(head.matrix_basis)
    scene = bl.context.scene
    scene.facedrive.head_motion = True
    for _ in range(2):
        drive_grid(bl, head, grid_clip)
        paths = {(fc.data_path, fc.array_index) for fc in fcurves.action_fcurves(fcurves.fit_action(head))}
        assert {("location", i) for i in range(3)} | {("rotation_quaternion", i) for i in range(4)} <= paths
        turns = []
        for f in range(1, 76, 2):
            scene.frame_set(f)
            m = np.array(head.matrix_basis)
            rel = np.linalg.solve(before[:3, :3], m[:3, :3])
            turns.append(np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1))))
        # A frontal speaker: the head turns, by less than a head-turn (the error it guards: the import's 90°).
        assert 0.05 < max(turns) < 15.0, max(turns)
        assert "head motion: turns up to" in head.facedrive.details
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    np.testing.assert_allclose(np.array(head.matrix_basis), before, atol=1e-6)
    scene.facedrive.head_motion = False
    drive_grid(bl, head, grid_clip)
    scene.frame_set(40)
    np.testing.assert_allclose(np.array(head.matrix_basis), before, atol=1e-6)


def _armature(bl, name="Rig"):
    """An armature turned and moved away from the world's axes, with a bone 'Head' from the neck up and
    a little forward (tilted), the face object active again afterwards."""
    from mathutils import Euler

    head = bl.context.active_object
    rig = bl.data.objects.new(name, bl.data.armatures.new(name))
    bl.context.scene.collection.objects.link(rig)
    rig.location = (0.05, 0.4, -0.3)
    rig.rotation_euler = Euler((0.1, -0.2, 0.7))
    bl.context.view_layer.objects.active = rig
    bl.ops.object.mode_set(mode="EDIT")
    b = rig.data.edit_bones.new("Head")
    b.head, b.tail, b.roll = (0.0, 0.0, 0.0), (0.02, -0.05, 0.25), 0.4
    bl.ops.object.mode_set(mode="OBJECT")
    rig.pose.bones["Head"].rotation_mode = "XYZ"
    bl.context.view_layer.objects.active = head
    head.select_set(True)
    return rig


def test_head_motion_on_a_bone_moves_the_head_as_on_the_object(bl, head, grid_clip):
    """Head Motion with a Head Rig and Head Bone: the bone gets the location and rotation curves (in its
    own rotation mode, in an NLA track on the armature), the face object's transform stays, and a face
    parented to the bone stands in the world, frame by frame, where Head Motion on the object put it;
    Clear takes the bone's track and action away, and the bone is back at rest."""
    from mathutils import Quaternion

    from facedrive.facedrive_addon import fcurves

    head.rotation_mode = "QUATERNION"
    head.rotation_quaternion = Quaternion((1.0, 0.0, 0.0), np.radians(90.0))
    head.location = (0.3, -0.2, 0.1)
    scene = bl.context.scene
    scene.facedrive.head_motion = True
    drive_grid(bl, head, grid_clip)
    frames = range(1, 76, 3)
    on_object = []
    for f in frames:
        scene.frame_set(f)
        on_object.append(np.array(head.matrix_world))
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    rest = head.matrix_world.copy()
    rig = _armature(bl)
    head.parent, head.parent_type, head.parent_bone = rig, "BONE", "Head"
    bl.context.view_layer.update()
    head.matrix_world = rest
    bl.context.view_layer.update()
    basis = np.array(head.matrix_basis)
    head.facedrive.head_rig, head.facedrive.head_bone = rig, "Head"
    # The same tracks fitted again: tracking again starts from the first frame's markers, which the clip
    # keeps as 32-bit floats, and a start moved by 1e-5 px follows the face up to 0.5 px differently.
    assert bl.ops.facedrive.fit_curves() == {"FINISHED"}
    assert not {fc.data_path for fc in fcurves.action_fcurves(fcurves.fit_action(head))} & {"location", "rotation_quaternion"}
    act = head.facedrive.head_action
    assert act is not None and any(st.action == act for t in rig.animation_data.nla_tracks for st in t.strips)
    paths = {(fc.data_path, fc.array_index) for fc in fcurves.action_fcurves(act)}
    assert {('pose.bones["Head"].location', i) for i in range(3)} | {('pose.bones["Head"].rotation_euler', i)
                                                                       for i in range(3)} == paths
    turned = 0.0
    for f, want in zip(frames, on_object):
        scene.frame_set(f)
        np.testing.assert_allclose(np.array(head.matrix_basis), basis, atol=1e-6)
        np.testing.assert_allclose(np.array(head.matrix_world), want, atol=1e-4, err_msg=f"frame {f}")
        turned = max(turned, np.degrees(rig.pose.bones["Head"].matrix_basis.to_quaternion().angle))
    assert turned > 0.05, turned
    assert "on bone 'Head' of 'Rig'" in head.facedrive.details
    act_name = act.name
    assert bl.ops.facedrive.clear() == {"FINISHED"}
    assert act_name not in bl.data.actions and rig.animation_data is None
    scene.frame_set(40)
    np.testing.assert_allclose(np.array(rig.pose.bones["Head"].matrix_basis), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(np.array(head.matrix_world), np.array(rest), atol=1e-6)


def test_the_neutral_frame_is_picked_shown_and_can_be_set(bl, head, grid_clip):
    """By default the fit picks the neutral frame from the clip and says which; Go to Neutral shows it;
    Set Neutral Here takes another frame, and the next fit measures from that one."""
    from facedrive.facedrive_addon.core.curves import CurveParams, compute_curves
    from facedrive.facedrive_addon.workflow import points_from_clip

    scene = drive_grid(bl, head, grid_clip)
    st = head.facedrive
    assert scene.facedrive.neutral_mode == "AUTO"
    assert f"neutral frame {st.neutral_frame} picked" in st.details
    pts, present, frames = points_from_clip(scene.active_clip)
    # The same pick as the core makes on the same tracks.
    picked = compute_curves(pts, frames=frames, valid=present, params=CurveParams(neutral=None))
    assert st.neutral_frame == int(frames[picked.neutral])
    assert bl.ops.facedrive.goto_neutral() == {"FINISHED"} and scene.frame_current == st.neutral_frame
    other = 1 if st.neutral_frame > 5 else 60
    scene.frame_set(other)
    assert bl.ops.facedrive.set_neutral() == {"FINISHED"}
    assert scene.facedrive.neutral_mode == "FRAME" and scene.facedrive.neutral_offset == other - int(frames[0])
    assert bl.ops.facedrive.fit_curves() == {"FINISHED"}
    assert st.neutral_frame == other and f"neutral frame {other} (set)" in st.details
    scene.frame_set(other)
    assert max(head[p] for p in CURVE_PROPS) < 0.1           # nothing moves at the neutral frame itself


def test_the_clips_lens_takes_the_head_pose_out_once_it_is_set(bl, head, grid_clip):
    """Blender gives every clip a 24 mm lens, which says nothing of the camera: the calibrated curves take
    the head's pose out as a distant camera sees it, and say how to do better. With the lens set in the
    Clip Editor (Track ▸ Camera) the next fit takes it out as that lens sees it, the same as the core
    given the focal length and optical centre in pixels."""
    from facedrive.facedrive_addon.core.curves import compute_curves
    from facedrive.facedrive_addon.workflow import points_from_clip

    scene = drive_grid(bl, head, grid_clip)
    st = head.facedrive
    assert scene.facedrive.curve_scale == "CALIBRATED"
    assert "as a distant camera sees it" in st.details and "Track ▸ Camera" in st.details
    cam = scene.active_clip.tracking.camera
    cam.focal_length = 50.0
    assert bl.ops.facedrive.fit_curves() == {"FINISHED"}
    assert "the clip's 50 mm lens" in st.details, st.details
    pts, present, frames = points_from_clip(scene.active_clip)
    h = scene.active_clip.size[1]
    params = scene.facedrive.curve_params()
    from dataclasses import replace

    want = compute_curves(pts, frames=frames, valid=present, fit=scene.facedrive.fit_settings(),
                          params=replace(params, focal_px=cam.focal_length_pixels,
                                         centre=(cam.principal_point_pixels[0], h - cam.principal_point_pixels[1])))
    got = []
    for f in frames[::10]:
        scene.frame_set(int(f))
        got.append([head[p] for p in CURVE_PROPS])
    np.testing.assert_allclose(got, want.fitted[::10], atol=1e-5)


def test_an_older_rig_keeps_deforming_as_it_did_until_set_up_again(bl, head):
    """An object rigged by an earlier release (rig version 1, its jaw α never touched) deforms by that
    version's definition; Set Up Rig moves it to the newest, with that version's jaw α."""
    import math

    from facedrive.facedrive_addon import rig_io, workflow
    from facedrive.facedrive_addon.core.rig_versions import RIG_VERSION, definition_of

    workflow.setup_rig(head)
    assert head.facedrive.rig_version == RIG_VERSION
    assert head.facedrive.jaw_alpha == pytest.approx(math.radians(definition_of(RIG_VERSION).jaw.alpha_deg))
    names_new = rig_io.driver_for(head).rig.muscle_names
    head.facedrive.rig_version = 1                  # as a file from the earlier release reads
    head.facedrive.property_unset("jaw_alpha")
    old = rig_io.driver_for(head)
    assert "frontalis_inner.L" in old.rig.muscle_names and "frontalis_inner.L" not in names_new
    assert head.facedrive.jaw_alpha == pytest.approx(math.radians(10.0))
    assert rig_io.rig_version_note(head) == f"version 1 (Set Up Rig: version {RIG_VERSION})"   # as the panel says
    workflow.setup_rig(head)
    assert head.facedrive.rig_version == RIG_VERSION and rig_io.driver_for(head).rig.muscle_names == names_new
    assert rig_io.rig_version_note(head) == f"version {RIG_VERSION}"


def test_a_jaw_vertex_group_follows_the_jaw(bl, head):
    """Vertices in the group "FaceDrive jaw" follow the jaw by their weight, over the rig's own weights:
    here a patch of the forehead, which the jaw never moves by itself."""
    from facedrive.facedrive_addon import rig_io, workflow

    workflow.setup_rig(head)
    drv = rig_io.driver_for(head)
    rest = rig_io.rest_positions(head)
    lm = rig_io.landmarks_of(head)
    from facedrive.facedrive_addon.core.landmarks import face_frame

    frame = face_frame(lm)
    above = frame.to_object(frame.to_face(lm["P11"]) + (0.0, 0.4, 0.0))
    centre = rest[np.argmin(np.linalg.norm(rest - above, axis=1))]
    forehead = np.flatnonzero(np.linalg.norm(rest - centre, axis=1) < 0.1 * frame.unit)
    assert forehead.size and np.abs(drv.offsets(np.array([1.0, 0, 0, 0, 0]))[forehead]).max() == 0.0
    vg = head.vertex_groups.new(name=rig_io.JAW_GROUP)
    vg.add(forehead.tolist(), 0.5, "REPLACE")
    workflow.setup_rig(head)
    drv = rig_io.driver_for(head)
    moved = np.linalg.norm(drv.offsets(np.array([1.0, 0, 0, 0, 0]))[forehead], axis=1)
    assert moved.min() > 0.0
    np.testing.assert_allclose(drv.rig.jaw.weights[forehead], 0.5)
