"""The batch command a pipeline runs: synchronous from a script, result saved in the same run, errors
exit non-zero with the message on stderr (bpy module, a fresh process per run)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SAMPLE = REPO / "sample_blends" / "sample_head.blend"


def run(code, tmp_path):
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(tmp_path / "user")}
    prelude = f"import sys; sys.path.insert(0, {str(REPO / 'scripts')!r}); from _addon import import_addon; import_addon()\n"
    return subprocess.run([sys.executable, "-c", prelude + textwrap.dedent(code)], env=env, capture_output=True,
                          text=True, timeout=600)


def test_batch_track_and_drive_then_save(tmp_path):
    out = tmp_path / "driven.blend"
    r = run(f"""
        import bpy
        bpy.ops.wm.open_mainfile(filepath={str(SAMPLE)!r})
        bpy.context.view_layer.objects.active = bpy.data.objects["FaceDrive head"]
        assert bpy.ops.facedrive.track_and_drive() == {{"FINISHED"}}
        bpy.ops.wm.save_as_mainfile(filepath={str(out)!r})
        """, tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert out.exists()
    check = run(f"""
        import bpy
        bpy.ops.wm.open_mainfile(filepath={str(out)!r})
        head = bpy.data.objects["FaceDrive head"]
        assert head.facedrive.driving and len(bpy.context.scene.active_clip.tracking.tracks) == 15
        bpy.context.scene.frame_set(130)
        print("MOUTH", head["fd_mouth"])
        """, tmp_path)
    assert check.returncode == 0, check.stderr[-2000:]
    assert float(check.stdout.split("MOUTH")[1].split()[0]) > 0.5


def test_batch_error_exits_non_zero_with_the_message(tmp_path):
    r = run(f"""
        import bpy
        bpy.ops.wm.open_mainfile(filepath={str(SAMPLE)!r})
        bpy.context.view_layer.objects.active = bpy.data.objects["FaceDrive head"]
        bpy.ops.facedrive.track_and_drive(clip_path="/nowhere/take3.mp4")
        """, tmp_path)
    assert r.returncode != 0
    assert "No clip at '/nowhere/take3.mp4'" in r.stderr


@pytest.mark.shared_data
def test_batch_drives_a_characters_arkit_keys_and_the_file_plays_without_the_addon(tmp_path, shared_data, grid_clip):
    """Issue 19: a character with ARKit shape keys (ICT's head, its 53 scans as keys), driven by the batch
    command, saved; opened again in a Blender without FaceDrive, its keys still follow the curves."""
    scene = tmp_path / "character.blend"
    make = run(f"""
        import bpy, sys
        from film_ict import add_ict_head
        from ict import ICT
        ict = ICT({str(shared_data / 'ict_facekit')!r})
        bpy.ops.wm.read_factory_settings(use_empty=True)
        obj, _ = add_ict_head(bpy.context.scene.collection, ict, keys=sorted(ict.expressions))
        for kb in obj.data.shape_keys.key_blocks[1:]:
            kb.value = 0.0
        bpy.ops.wm.save_as_mainfile(filepath={str(scene)!r})
        """, tmp_path)
    assert make.returncode == 0, make.stderr[-2000:]
    out = tmp_path / "driven.blend"
    r = run(f"""
        import bpy
        bpy.ops.wm.open_mainfile(filepath={str(scene)!r})
        bpy.context.view_layer.objects.active = bpy.data.objects["ICT head"]
        assert bpy.ops.facedrive.track_and_drive(clip_path={str(grid_clip)!r}) == {{"FINISHED"}}
        bpy.ops.wm.save_as_mainfile(filepath={str(out)!r})
        """, tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(tmp_path / "bare")}
    check = subprocess.run([sys.executable, "-c", textwrap.dedent(f"""
        import sys
        import bpy
        bpy.ops.wm.open_mainfile(filepath={str(out)!r})
        assert not any(m.split(".")[0] == "facedrive" for m in sys.modules)       # no add-on in this Blender
        obj, scene = bpy.data.objects["ICT head"], bpy.context.scene
        worst, mouth = 0.0, 0.0
        for f in range(scene.frame_start, scene.frame_end + 1):
            scene.frame_set(f)
            worst = max(worst, abs(obj.data.shape_keys.key_blocks["jawOpen"].value - obj["fd_mouth"]))
            mouth = max(mouth, obj["fd_mouth"])
        print("WORST", worst, "MOUTH", mouth)
        """)], env=env, capture_output=True, text=True, timeout=600)
    assert check.returncode == 0, check.stderr[-2000:]
    worst, mouth = (float(check.stdout.split(k)[1].split()[0]) for k in ("WORST", "MOUTH"))
    assert worst < 1e-5 and mouth > 0.05, check.stdout[-500:]
