"""The built zip in a real Blender binary (Debian's 4.3, Python 3.13, its own numpy 2 and scipy), through
../shared/tools/real-blender: install, the batch command on the sample scene, a failing batch command.

Skips (with the reason) where that tool or its prepared root is not there; build the root once with
``../shared/tools/real-blender -- true``. The N-panel screenshot in docs/panel.png comes from
scripts/panel_screenshot.py run the same way under ``--gui``.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TOOL = REPO.parent / "shared" / "tools" / "real-blender"
ROOT = Path(os.environ.get("REAL_BLENDER_ROOT", "/var/tmp/real-blender-trixie"))


@pytest.fixture(scope="module")
def real_blender():
    if not TOOL.exists():
        pytest.skip(f"no real Blender here ({TOOL} is missing)")
    if not (ROOT / ".ready").exists():
        pytest.skip(f"the real Blender root {ROOT} is not prepared (run {TOOL} -- true once)")

    def run(cmd):
        return subprocess.run([str(TOOL), "--", "bash", "-c", cmd], cwd=REPO, capture_output=True, text=True,
                              timeout=900)
    return run


def test_install_and_batch_in_blender_4_3(real_blender, linux_zip):
    rel = linux_zip.relative_to(REPO)
    r = real_blender(f"rm -rf /tmp/fdu; BLENDER_USER_RESOURCES=/tmp/fdu blender -b --python-exit-code 1 "
                     f"--python tests/install/_install_run.py -- /project/{rel} /project/sample_blends/sample_head.blend")
    line = next((ln for ln in r.stdout.splitlines() if ln.startswith("FACEDRIVE_REPORT ")), None)
    assert r.returncode == 0 and line, r.stdout[-3000:] + r.stderr[-3000:]
    report = json.loads(line.split(" ", 1)[1])
    assert report["blender"].startswith("4.3") and report["python"].startswith("3.13")
    assert report["enabled"] and report["result"] == ["FINISHED"] and report["driving"]
    assert report["numpy_after"] == report["numpy_before"]
    assert not report["after_uninstall"] and report["reinstalled"]
    assert report["portrait_read"] == report["portrait_shown"] == [64, 96], report   # 4.3 shows it as stored
    assert "a phone's portrait video): Blender 4.3 shows it as stored" in report["portrait_track"], report
    # The batch command as the README gives it, after installing; then a failing one.
    install = (f"rm -rf /tmp/fdb; export BLENDER_USER_RESOURCES=/tmp/fdb; blender -b --python-expr "
               f"\"import bpy; bpy.ops.extensions.package_install_files(filepath='/project/{rel}', "
               f"repo='user_default', enable_on_install=True); bpy.ops.wm.save_userpref()\" >/dev/null 2>&1; ")
    ok = real_blender(install + "blender -b /project/sample_blends/sample_head.blend --python-exit-code 1 "
                      "--python-expr \"import bpy; bpy.context.view_layer.objects.active = "
                      "bpy.data.objects['FaceDrive head']; bpy.ops.facedrive.track_and_drive(); "
                      "bpy.ops.wm.save_as_mainfile(filepath='/tmp/fdb/driven.blend')\" && ls /tmp/fdb/driven.blend")
    assert ok.returncode == 0 and "driven.blend" in ok.stdout, ok.stdout[-2000:] + ok.stderr[-2000:]
    bad = real_blender(install + "blender -b /project/sample_blends/sample_head.blend --python-exit-code 1 "
                       "--python-expr \"import bpy; bpy.context.view_layer.objects.active = "
                       "bpy.data.objects['FaceDrive head']; bpy.ops.facedrive.track_and_drive(clip_path='/no/such.mp4')\"")
    assert bad.returncode != 0
    assert "No clip at '/no/such.mp4'" in bad.stdout + bad.stderr
