"""Build the FaceDrive extension zips with Blender's own packager (``make build``).

    .venv/bin/python scripts/build_extension.py [--platforms linux-x64 windows-x64 …] [--out build]

1. Downloads (pip, from the package index; cached in build/wheels) the exact
   opencv-contrib-python-headless and scipy wheels of requirements.txt for each platform, for the
   Python of Blender 4.2–5.0 (3.11) and of newer and distribution builds (3.13). OpenCV's wheels are
   abi3 (one serves both); numpy is never bundled: Blender's own stays.
2. Stages the add-on (the manifest's own exclude patterns apply) with a manifest that lists the
   wheels and the platforms.
3. Runs ``blender_ext.py build --split-platforms`` (one zip per platform) and ``validate`` on the
   manifest and on every zip.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

PLATFORMS = {
    # Blender platform → pip platform tags (newest first; pip takes any that match)
    "linux-x64": ["manylinux_2_17_x86_64", "manylinux2014_x86_64"],
    "windows-x64": ["win_amd64"],
    # macOS: the oldest release a wheel supports first (OpenCV 4.11 itself needs macOS 13)
    "macos-arm64": ["macosx_12_0_arm64", "macosx_13_0_arm64", "macosx_11_0_arm64", "macosx_14_0_arm64"],
    "macos-x64": ["macosx_10_13_x86_64", "macosx_12_0_x86_64", "macosx_13_0_x86_64", "macosx_14_0_x86_64"],
}
PYTHONS = ("3.11", "3.13")
PACKAGES = ("opencv-contrib-python-headless", "scipy")


def pinned(name: str) -> str:
    for line in (REPO / "requirements.txt").read_text().splitlines():
        m = re.match(rf"^{re.escape(name)}==(\S+)", line.strip())
        if m:
            return f"{name}=={m.group(1)}"
    raise SystemExit(f"{name} is not pinned in requirements.txt")


def packager() -> Path:
    import bpy

    p = Path(bpy.utils.system_resource("SCRIPTS")) / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    if not p.is_file():
        raise SystemExit(f"Blender's extension packager is not at {p}")
    return p


def download(platforms, cache: Path) -> list[Path]:
    """One wheel per (platform, Python, package), as pip picks it for those tags."""
    want = []
    for plat in platforms:
        for py in PYTHONS:
            for pkg in PACKAGES:
                dest = cache / plat / py / pkg
                dest.mkdir(parents=True, exist_ok=True)
                cmd = [sys.executable, "-m", "pip", "download", "--quiet", "--disable-pip-version-check",
                       "--only-binary=:all:", "--no-deps", "--dest", str(dest), "--python-version", py,
                       "--implementation", "cp", pinned(pkg)]
                for tag in PLATFORMS[plat]:
                    cmd += ["--platform", tag]
                subprocess.run(cmd, check=True)
                got = sorted(dest.glob("*.whl"), key=lambda w: w.stat().st_mtime)
                if not got:
                    raise SystemExit(f"no {pkg} wheel for {plat}, Python {py}")
                want.append(got[-1])
    unique = {w.name: w for w in want}                       # OpenCV's abi3 wheel serves both Pythons
    return sorted(unique.values(), key=lambda w: w.name)


def _matches(wheel_name: str, platform: str) -> bool:
    return {"linux-x64": "manylinux" in wheel_name and "x86_64" in wheel_name,
            "windows-x64": "win_amd64" in wheel_name,
            "macos-arm64": "macosx" in wheel_name and "arm64" in wheel_name,
            "macos-x64": "macosx" in wheel_name and "x86_64" in wheel_name}[platform]


def stage(wheels, platforms, folder: Path) -> Path:
    if folder.exists():
        shutil.rmtree(folder)
    manifest = (REPO / "blender_manifest.toml").read_text()
    keep = ("__init__.py", "blender_manifest.toml", "LICENSE", "facedrive_addon", "operators", "panels")
    for name in keep:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, folder / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            folder.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, folder / name)
    (folder / "wheels").mkdir()
    for w in wheels:
        shutil.copy2(w, folder / "wheels" / w.name)
    lines = ", ".join(f'"./wheels/{w.name}"' for w in wheels)
    plats = ", ".join(f'"{p}"' for p in platforms)
    extra = f"\nplatforms = [{plats}]\nwheels = [{lines}]\n"
    text = manifest.replace("\n[permissions]", extra + "\n[permissions]", 1)
    (folder / "blender_manifest.toml").write_text(text)
    return folder


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--platforms", nargs="+", default=list(PLATFORMS), choices=list(PLATFORMS))
    ap.add_argument("--out", default=str(REPO / "build"))
    args = ap.parse_args(argv)
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    tool = packager()
    subprocess.run([sys.executable, str(tool), "validate", str(REPO)], check=True)
    wheels = download(args.platforms, out / "wheels")
    if not wheels:
        raise SystemExit("no wheels downloaded")
    print("wheels:\n  " + "\n  ".join(w.name for w in wheels))
    src = stage(wheels, args.platforms, out / "staging")
    subprocess.run([sys.executable, str(tool), "validate", str(src)], check=True)
    dist = out / "dist"
    if dist.exists():
        shutil.rmtree(dist)
    dist.mkdir()
    cmd = [sys.executable, str(tool), "build", "--source-dir", str(src), "--output-dir", str(dist)]
    cmd.append("--split-platforms")
    subprocess.run(cmd, check=True, env={**os.environ})
    zips = sorted(dist.glob("*.zip"))
    for z in zips:
        subprocess.run([sys.executable, str(tool), "validate", str(z)], check=True)
        print(f"built {z} ({z.stat().st_size / 1e6:.0f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
