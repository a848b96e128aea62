"""How well the head's pose is recovered from the points: faces sampled from ICT-FaceKit's identity shapes
(``ICT.sampled_face``, seeds 0–9: as different from ICT's neutral as the scanned people are; not among
the faces the depth model was fitted on, seeds 1000–2999), turned and nodded, as a camera in front sees them: far away (orthographic),
then near an 85 mm lens (pinhole), with the focal length and without.

    .venv/bin/python bench/bench_pose.py

Goals (issue 18): the recovered rotation within 2° of the truth; a turn alone moves every curve below 0.1.
"""
from _common import REPO, ict_facekit, table  # noqa: E402  (sets the thread count first)

import sys

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(REPO / "scripts"))


def main():
    ict = ict_facekit()
    if ict is None:
        return 1

    from facedrive_addon.core.pose import head_pose
    from tests.core.test_calibrated_scale import other_faces, turned

    identities = other_faces(ict)
    rows = []
    for yaw, pitch in [(y, p) for y in (-25, 0, 25) for p in (-15, 0, 15) if (y, p) != (0, 0)]:
        errs = []
        want = Rotation.from_euler("yx", [yaw, pitch], degrees=True)
        for ident in identities:
            pose = head_pose(np.stack([turned(ict, ident, 0, 0), turned(ict, ident, yaw, pitch)]))
            errs.append(np.degrees((want.inv() * Rotation.from_rotvec(pose.rotvec[1])).magnitude()))
        rows.append([f"{yaw:+d}°", f"{pitch:+d}°", f"{np.median(errs):.2f}°", f"{max(errs):.2f}°"])
    table(rows, ["yaw", "pitch", f"median error ({len(identities)} faces)", "worst"])

    # Near the camera: a pinhole view (the rendered test scene's 85 mm lens, 240 px), every turn above.
    from tests.core.test_head_pose import CENTRE, FOCAL, pinhole

    turns = [(y, p) for y in (-25, 0, 25) for p in (-15, 0, 15) if (y, p) != (0, 0)]
    rows = []
    for distance in (40.0, 80.0, 200.0):
        errs = {"pinhole (focal known)": [], "scaled orthographic": []}
        for ident in identities:
            frames = np.stack([pinhole(ict, ident, 0, 0, distance)] + [pinhole(ict, ident, y, p, distance) for y, p in turns])
            want = [Rotation.from_euler("yx", [y, p], degrees=True) for y, p in turns]
            for name, focal in (("pinhole (focal known)", FOCAL), ("scaled orthographic", None)):
                pose = head_pose(frames, centre=CENTRE, focal_px=focal)
                errs[name] += [np.degrees((w.inv() * Rotation.from_rotvec(r)).magnitude())
                               for r, w in zip(pose.rotvec[1:], want)]
        for name, e in errs.items():
            rows.append([f"{distance:.0f} cm", name, f"{np.median(e):.2f}°", f"{max(e):.2f}°"])
    print()
    table(rows, ["head from an 85 mm lens", "fit", f"median error ({len(identities)} faces, ±25°/±15°)", "worst"])

    # What a turn alone reads as on the calibrated scale (issue 18's bound: every curve below 0.1).
    from facedrive_addon.core.curves import CURVES, raw_curves
    from tests.core.test_calibrated_scale import CAL, TURNS

    rows = []
    for yaw, pitch in TURNS:
        r = np.array([raw_curves(np.stack([turned(ict, i, 0, 0), turned(ict, i, yaw, pitch)]), CAL)[1] for i in identities])
        rows.append([f"{yaw:+d}°", f"{pitch:+d}°"] + [f"{v:.3f}" for v in r.max(axis=0)])
    print()
    table(rows, ["yaw", "pitch"] + [f"{c}, highest of {len(identities)} faces" for c in CURVES])
    return 0


if __name__ == "__main__":
    sys.exit(main())
