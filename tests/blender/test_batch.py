"""The batch command a pipeline runs: synchronous from a script, result saved in the same run, errors
exit non-zero with the message on stderr (bpy module, a fresh process per run)."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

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
