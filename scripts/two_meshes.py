"""One rig definition on two meshes of different topology and density, driven by the same curves.

    .venv/bin/python scripts/two_meshes.py [--out out/two_meshes.png]

The sample head (latitude-longitude quads, split lips, ~21k vertices) and a second head built
differently (a subdivided icosphere shrink-wrapped onto the same shape: triangles, fused lips, its own
density), each rigged from its own landmarks, each driven by the same five curve values at a few
moments of the sample laugh and rendered from the front: one row per mesh.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts"))

from _addon import import_addon  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "out" / "two_meshes.png"))
    ap.add_argument("--size", type=int, default=200)
    args = ap.parse_args(argv)
    import_addon()
    import bpy
    import cv2
    import numpy as np

    from facedrive.facedrive_addon import fcurves, sample, workflow
    from facedrive.facedrive_addon.samples.head import HeadParams
    from facedrive.facedrive_addon.samples.performance import laugh

    moments = (1, 70, 88, 130, 190)
    truth = laugh(250)
    rows = []
    for topo in ("latlong", "ico"):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        scene = bpy.context.scene
        head = sample.add_sample_head(scene.collection, HeadParams(topology=topo), name=f"head {topo}")
        sample.add_studio(scene, args.size, args.size)
        bpy.context.view_layer.objects.active = head
        print(workflow.setup_rig(head))
        fcurves.write_fit(head, np.arange(1, 251), truth, truth)
        workflow.start_driving(head, scene)
        tiles = []
        tmp = Path(args.out).with_suffix(".tmp.png")
        if hasattr(scene.render.image_settings, "media_type"):
            scene.render.image_settings.media_type = "IMAGE"
        scene.render.image_settings.file_format = "PNG"
        for f in moments:
            scene.frame_set(f)
            scene.render.filepath = str(tmp)
            bpy.ops.render.render(write_still=True)
            img = cv2.imread(str(tmp))
            cv2.putText(img, f"{topo}, {len(head.data.vertices)} v, frame {f}", (4, 14),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.38, (255, 255, 255), 1)
            tiles.append(img)
        tmp.unlink(missing_ok=True)
        rows.append(np.hstack(tiles))
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(args.out, np.vstack(rows))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
