"""Per-frame cost of scene.frame_set with the FaceDrive handler driving a face, against Blender's own
evaluation of 10 animated shape keys on the same mesh, in one run (bpy module).

    .venv/bin/python bench/bench_handler.py

Goal (issue 4): the handler's frame at most 0.5× the native 10-shape-key frame, at 50k and 200k vertices.
Both ratios are printed: of each side's best round, and the median of the rounds' own ratios (each
round measures the three scenes back to back, so a slow spell of this shared machine hits both).
"""
from _common import table  # noqa: E402  (sets the thread count first)

import sys
import time

import numpy as np

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "scripts"))
from _addon import import_addon  # noqa: E402

SIZES = {"50k": (280, 178), "200k": (560, 356)}
FRAMES = 120
ROUNDS = 9


def per_frame(scene, frames=FRAMES):
    t0 = time.perf_counter()
    for f in range(1, frames + 1):
        scene.frame_set(f)
    return (time.perf_counter() - t0) / frames


def alternating(scenes, rounds=ROUNDS):
    """Per-frame time of each scene in each round, the scenes measured in turn round after round, so
    that a disturbance of this shared machine hits both sides of a round's ratio alike: (rounds, scenes)."""
    return np.array([[per_frame(sc) for sc in scenes] for _ in range(rounds)])


def new_scene(bpy, name):
    sc = bpy.data.scenes.new(name)
    sc.frame_start, sc.frame_end = 1, FRAMES
    return sc


def main():
    import_addon()
    import bpy

    from facedrive.facedrive_addon import fcurves, mesh_io, rig_io, workflow
    from facedrive.facedrive_addon.samples.head import HeadParams, make_head
    from facedrive.facedrive_addon.samples.performance import laugh

    rows = []
    for label, (na, nd) in SIZES.items():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        empty, native_sc, face_sc = (new_scene(bpy, n) for n in ("empty", "native", "facedrive"))
        head = make_head(HeadParams(n_around=na, n_down=nd))
        n = len(head.vertices)
        # Native yardstick: the same mesh with 10 shape keys animated, in a scene of its own.
        me = mesh_io.new_mesh("native", head.vertices, head.faces)
        nat = bpy.data.objects.new("native", me)
        native_sc.collection.objects.link(nat)
        nat.shape_key_add(name="Basis", from_mix=False)
        rng = np.random.default_rng(0)
        act, fcs = fcurves.new_action("native keys", me.shape_keys)
        for k in range(10):
            kb = nat.shape_key_add(name=f"k{k}", from_mix=False)
            rig_io.write_key(kb, (head.vertices + rng.normal(0, 1e-3, head.vertices.shape)).astype(np.float32))
            fcurves.keyed_curve(fcs, f'key_blocks["k{k}"].value', np.arange(1, FRAMES + 1),
                                rng.uniform(0, 1, FRAMES), "LINEAR")
        ad = me.shape_keys.animation_data_create()
        ad.action = act
        if hasattr(ad, "action_slot") and len(act.slots):
            ad.action_slot = act.slots[0]
        # FaceDrive: the same head driven by a known laugh, in its own scene.
        me2 = mesh_io.new_mesh("face", head.vertices, head.faces)
        face = bpy.data.objects.new("face", me2)
        face_sc.collection.objects.link(face)
        rig_io.store_landmarks(face, head.landmarks)
        workflow.setup_rig(face, face_sc)
        c = laugh(FRAMES)
        fcurves.write_fit(face, np.arange(1, FRAMES + 1), c, c)
        workflow.start_driving(face, face_sc)
        t = alternating([empty, native_sc, face_sc])
        base, native, driven = t.min(axis=0)
        per_round = (t[:, 2] - t[:, 0]) / np.maximum(t[:, 1] - t[:, 0], 1e-9)
        rows.append([label, f"{n}", f"{1e3 * base:.2f}", f"{1e3 * (native - base):.2f}",
                     f"{1e3 * (driven - base):.2f}", f"{(driven - base) / max(native - base, 1e-9):.2f}×",
                     f"{np.median(per_round):.2f}× ({per_round.min():.2f}–{per_round.max():.2f})"])
    table(rows, ["mesh", "vertices", "frame_set, empty scene (ms)", "10 native shape keys (ms)",
                 "FaceDrive handler (ms)", "FaceDrive / native (best of each)",
                 "FaceDrive / native, per round: median (range)"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
