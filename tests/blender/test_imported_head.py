"""A head as a user brings it: ICT-FaceKit's neutral (MIT; ../shared/data/ict_facekit) through Blender's
OBJ importer, which leaves its axis conversion on the object as a 90° rotation. Add Landmarks and
Track & Drive must read the head where it stands in the scene, not as its mesh data lies."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tests.blender.conftest import key_co

pytestmark = pytest.mark.shared_data
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))

TRANSFORM_ERROR = 0.5   # eye distances: mesh axes taken for scene axes put landmarks ≥ 1 E off (inside the head)
GOAL_MEAN, GOAL_MAX = 0.05, 0.10      # issue 16's goals for the guess


@pytest.fixture
def ict_head(bl, shared_data):
    """The imported head, active, and its true landmarks in world space (from ICT's landmark vertices)."""
    from ict import ICT

    from facedrive.facedrive_addon.core import points as P

    folder = shared_data / "ict_facekit"
    bl.ops.wm.obj_import(filepath=str(folder / "generic_neutral_mesh.obj"))
    obj = bl.context.selected_objects[0]
    bl.context.view_layer.objects.active = obj
    ict = ICT(folder)
    m = np.array(obj.matrix_world)
    pts = ict.points(ict.neutral) @ m[:3, :3].T + m[:3, 3]
    truth = {p.id: pts[i] for i, p in enumerate(P.POINTS)}
    return obj, truth


def landmark_errors(bl, obj, truth):
    from facedrive.facedrive_addon import rig_io

    world = {e[rig_io.LANDMARK_EMPTY_PROP]: np.array(e.matrix_world.translation)
             for e in bl.data.objects if rig_io.LANDMARK_EMPTY_PROP in e}
    e = np.linalg.norm(truth["P9"] - truth["P10"])
    return np.array([np.linalg.norm(world[k] - truth[k]) / e for k in truth])


def test_the_import_leaves_a_rotation_on_the_object(ict_head):
    obj, _ = ict_head
    assert abs(abs(obj.rotation_euler.x) - np.pi / 2) < 1e-6      # the premise of this module


def test_add_landmarks_reads_the_head_where_it_stands(bl, ict_head):
    obj, truth = ict_head
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    err = landmark_errors(bl, obj, truth)
    assert err.mean() < TRANSFORM_ERROR and err.max() < 2 * TRANSFORM_ERROR, err.round(3)


def test_add_landmarks_is_accurate(bl, ict_head):
    obj, truth = ict_head
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    err = landmark_errors(bl, obj, truth)
    assert err.mean() <= GOAL_MEAN and err.max() <= GOAL_MAX, err.round(3)


def test_add_landmarks_marks_the_ones_to_check(bl, ict_head):
    """The brows are hair, not shape: their empties are drawn as cubes and flagged, the others as spheres."""
    from facedrive.facedrive_addon import rig_io

    obj, _ = ict_head
    assert bl.ops.facedrive.add_landmarks() == {"FINISHED"}
    empties = {e[rig_io.LANDMARK_EMPTY_PROP]: e for e in obj.children if rig_io.LANDMARK_EMPTY_PROP in e}
    check = {k for k, e in empties.items() if e.get(rig_io.LANDMARK_CHECK_PROP)}
    assert check == {"P11", "P12", "P13", "P14"}
    assert {e.empty_display_type for k, e in empties.items() if k in check} == {"CUBE"}
    assert {e.empty_display_type for k, e in empties.items() if k not in check} == {"SPHERE"}


def test_track_and_drive_guesses_the_landmarks_and_moves_the_face(bl, ict_head, grid_clip):
    """No landmarks yet: Track & Drive guesses them, says so, and the speaker's face moves the imported
    head's face, not the back of its neck."""
    obj, truth = ict_head
    assert bl.ops.facedrive.track_and_drive(clip_path=str(grid_clip)) == {"FINISHED"}
    assert "landmarks guessed from the geometry" in obj.facedrive.status
    scene = bl.context.scene
    frames = range(scene.frame_start, scene.frame_end + 1)
    mouth = []
    for f in frames:
        scene.frame_set(f)
        mouth.append(obj["fd_mouth"])
    scene.frame_set(frames[int(np.argmax(mouth))])
    kb = obj.data.shape_keys.key_blocks
    rest = key_co(kb[0])
    driven = key_co(kb["FaceDrive"])
    m = np.array(obj.matrix_world)
    move = np.linalg.norm((driven - rest) @ m[:3, :3].T, axis=1)
    world = rest @ m[:3, :3].T + m[:3, 3]
    from facedrive.facedrive_addon.core.landmarks import face_frame

    q = face_frame(truth).to_face(world)                         # eye distances; w out of the face
    assert move.max() > 0.02 * np.linalg.norm(truth["P9"] - truth["P10"])      # the face moved
    top = move >= np.quantile(move, 0.995)
    # What moves most is on the face, before the ears (mesh axes taken for the scene's moved the back of
    # the neck instead, and nothing on the face).
    assert (q[top, 2] > -1.0).all()


def test_the_jaw_parts_lips_that_lie_on_each_other(bl, ict_head, shared_data):
    """ICT's lips are two surfaces touching along the mouth (no shared vertices, no coincident ones):
    with the true landmarks, the open jaw takes the lower lip's inner edge down with the chin while the
    upper lip's stays, as a mouth opens (before, both edges stayed and the lower lip only stretched)."""
    from ict import ICT

    from facedrive.facedrive_addon import rig_io, workflow
    from facedrive.facedrive_addon.core import points as P
    from facedrive.facedrive_addon.core.landmarks import face_frame

    obj, _ = ict_head
    ict = ICT(shared_data / "ict_facekit")
    v0 = ict.neutral                                          # the import keeps the file's axes in the mesh
    p = ict.points(v0)
    lm = {q.id: p[i] for i, q in enumerate(P.POINTS)}
    lm["EYE_L"], lm["EYE_R"] = v0[21451:23021].mean(axis=0), v0[23021:24591].mean(axis=0)
    lm["JAW"] = face_frame(lm).to_object([0.0, 0.272, -1.194])   # where the sample head has its pivot
    rig_io.store_landmarks(obj, lm)
    workflow.setup_rig(obj)
    drv = rig_io.driver_for(obj)
    off = drv.offsets(np.array([1.0, 0, 0, 0, 0]), drv.rig.default_gains(), None)
    inner_upper, inner_lower, chin = ict.landmarks68[[62, 66, 8]]
    drop = np.linalg.norm(off[chin])
    assert drop > 0.1 * ict.eye_distance(v0)
    assert np.linalg.norm(off[inner_lower]) > 0.5 * drop                 # the lower lip goes with the jaw
    assert np.linalg.norm(off[inner_upper]) < 0.1 * drop                 # the upper lip stays


def test_lower_teeth_and_tongue_follow_the_jaw_upper_teeth_and_eyes_stay(bl, ict_head, shared_data):
    """ICT's teeth are one piece each, its gums and tongue one more, its eyes their own: with the jaw
    open, the lower teeth go with the chin, the upper teeth and the eyes stay where they are (before,
    the parts inside the mouth followed the skin's weights, and upper teeth moved with the jaw)."""
    from ict import ICT

    from facedrive.facedrive_addon import rig_io, workflow

    obj, _ = ict_head
    ict = ICT(shared_data / "ict_facekit")
    import scan_match as S

    rig_io.store_landmarks(obj, S.true_landmarks(ict, ict.neutral))
    workflow.setup_rig(obj)
    drv = rig_io.driver_for(obj)
    off = np.linalg.norm(drv.offsets(np.array([1.0, 0, 0, 0, 0]), drv.rig.default_gains(), None), axis=1)
    e = ict.eye_distance(ict.neutral)
    chin = off[ict.landmarks68[8]]
    lower_incisor, upper_teeth, lower_molar = slice(19814, 19952), slice(17039, 19247), slice(19247, 19426)
    assert off[lower_incisor].min() > 0.5 * chin and off[lower_molar].min() > 0.3 * chin
    assert off[upper_teeth].max() < 0.01 * e          # every upper tooth, the front ones that hang low too
    assert off[21451:24591].max() < 1e-6 * e                       # the eyeballs
