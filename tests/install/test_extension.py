"""The built extension zip, installed into Blender as a user installs it (issue 6)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
RUN = Path(__file__).with_name("_install_run.py")
SAMPLE = REPO / "sample_blends" / "sample_head.blend"


def test_zip_holds_no_tests_or_data(linux_zip):
    import zipfile

    names = zipfile.ZipFile(linux_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    bad = [n for n in names if n.startswith(("tests/", "bench/", "sample_blends/", "scripts/", ".ci/"))
           or "__pycache__" in n]
    assert not bad, bad[:5]
    wheels = [n for n in names if n.startswith("wheels/")]
    assert any("opencv_contrib_python_headless" in w for w in wheels)
    assert any("scipy" in w and "cp311" in w for w in wheels) and any("scipy" in w and "cp313" in w for w in wheels)
    assert not any(w.startswith("wheels/numpy") for w in wheels)


def install_and_run(python, zip_path, tmp_path):
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(tmp_path / "user")}
    out = subprocess.run([str(python), str(RUN), str(zip_path), str(SAMPLE)], env=env, capture_output=True,
                         text=True, timeout=900)
    line = next((ln for ln in out.stdout.splitlines() if ln.startswith("FACEDRIVE_REPORT ")), None)
    assert out.returncode == 0 and line, out.stdout[-3000:] + out.stderr[-3000:]
    return json.loads(line.split(" ", 1)[1])


def check(report):
    assert report["enabled"], report
    assert report["result"] == ["FINISHED"], report
    assert report["driving"] and 0.0 <= report["fd_mouth_40"] <= 1.0
    assert report["numpy_after"] == report["numpy_before"], report
    assert not report["after_uninstall"] and not report["op_after_uninstall"], report
    assert report["reinstalled"], report
    assert report["portrait_read"] == report["portrait_shown"], report     # the picture Blender shows


def test_install_into_bpy_5(linux_zip, tmp_path):
    report = install_and_run(sys.executable, linux_zip, tmp_path)
    check(report)
    assert report["blender"].startswith("5.0") and report["numpy_before"] == "1.26.4"
    assert report["portrait_shown"] == [96, 64]                      # 5.0 turns it (4.4 on do)
    assert report["portrait_track"] == ["FINISHED"], report


def test_install_into_bpy_4_2_lts(linux_zip, tmp_path):
    """The oldest supported LTS, with Blender 4.2's own numpy 1.26 (a venv under build/, made once)."""
    venv = REPO / "build" / "venv-bpy42"
    py = venv / "bin" / "python"
    if not py.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check",
                        "bpy==4.2.23", "numpy==1.26.4"], check=True)
    report = install_and_run(py, linux_zip, tmp_path)
    check(report)
    assert report["blender"].startswith("4.2") and report["numpy_before"] == "1.26.4"
    assert report["portrait_shown"] == [64, 96]                      # 4.2 shows it as stored
    assert "a phone's portrait video): Blender 4.2 shows it as stored" in report["portrait_track"], report
