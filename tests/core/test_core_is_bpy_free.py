"""The core must import without Blender: pipelines and tests use it on plain Python."""
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def test_importing_every_core_module_does_not_import_bpy():
    modules = sorted(f"{pkg}.{p.stem}" for pkg in ("core", "samples")
                     for p in (REPO / "facedrive_addon" / pkg).glob("*.py") if p.stem != "__init__")
    code = (
        "import importlib, sys\n"
        f"for m in {modules!r}:\n"
        "    importlib.import_module('facedrive_addon.' + m)\n"
        "bad = sorted(k for k in sys.modules if k == 'bpy' or k.startswith(('bpy.', 'bpy_', 'mathutils')))\n"
        "assert not bad, bad\n"
        "print(len(sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert len(modules) >= 8
