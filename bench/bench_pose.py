"""How well the head's pose is recovered from the points: ICT-FaceKit identities other than the neutral
whose depths the fit uses, turned and nodded, as a camera in front sees them (orthographic).

    .venv/bin/python bench/bench_pose.py

Goal (issue 18): the recovered rotation within 2° of the truth.
"""
from _common import REPO, shared_data_dir, table  # noqa: E402  (sets the thread count first)

import sys

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(REPO / "scripts"))


def main():
    data = shared_data_dir()
    if data is None:
        print("no ../shared/data (set FACEDRIVE_SHARED_DATA): nothing measured")
        return 1
    from ict import ICT

    from facedrive_addon.core.pose import head_pose
    from tests.core.test_calibrated_scale import turned

    ict = ICT(data / "ict_facekit")
    with np.load(ict.folder / "identities_000_049.npz") as z:
        identities = [z[k].astype(np.float64) for k in sorted(z.files)[::5]]
    rows = []
    for yaw, pitch in [(y, p) for y in (-25, 0, 25) for p in (-15, 0, 15) if (y, p) != (0, 0)]:
        errs = []
        want = Rotation.from_euler("yx", [yaw, pitch], degrees=True)
        for ident in identities:
            pose = head_pose(np.stack([turned(ict, ident, 0, 0), turned(ict, ident, yaw, pitch)]))
            errs.append(np.degrees((want.inv() * Rotation.from_rotvec(pose.rotvec[1])).magnitude()))
        rows.append([f"{yaw:+d}°", f"{pitch:+d}°", f"{np.median(errs):.2f}°", f"{max(errs):.2f}°"])
    table(rows, ["yaw", "pitch", f"median error ({len(identities)} identities)", "worst"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
