"""Write facedrive_addon/samples/sample_head.npz: the default sample head as the code builds it, shipped
so that adding it in Blender takes a moment, not seconds (tests/core/test_sample_head_data.py checks it
is the code's own output and fails when it is stale).

    .venv/bin/python scripts/make_sample_head_data.py
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from facedrive_addon.samples.head import SHIPPED, make_head, save_head  # noqa: E402

if __name__ == "__main__":
    save_head(make_head(), SHIPPED)
    print(f"wrote {SHIPPED} ({SHIPPED.stat().st_size / 1e6:.2f} MB)")
