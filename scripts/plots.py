"""Plots for people to look at (matplotlib; used by the demo, not shipped in the extension)."""
from __future__ import annotations

import numpy as np

TITLES = ("l1 mouth (fd_mouth)", "l2 left eye (fd_eye_l)", "l3 right eye (fd_eye_r)",
          "l4 face (fd_face)", "l5 brow (fd_brow)")


def plot_curves(path, frames, raw, fitted, truth=None, title="", note=""):
    """The five curves as in the paper's Figs. 4–5: raw normalised samples beside the fitted curve
    (and, where known, the curve that drove the face)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(9, 10), sharex=True)
    for k, ax in enumerate(axes):
        ax.plot(frames, raw[:, k], ".", ms=3, color="0.45", label="raw samples (normalised)")
        ax.plot(frames, fitted[:, k], "-", lw=2, color="C3", label="fitted curve")
        if truth is not None:
            ax.plot(frames, truth[:, k], "--", lw=1.2, color="C0", label="curve that drove the face")
        ax.set_ylim(-0.05, 1.1)
        ax.set_ylabel(TITLES[k], fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("frame")
    fig.suptitle(title, fontsize=11)
    if note:
        fig.text(0.01, 0.005, note, fontsize=7, color="0.3")
    fig.tight_layout(rect=(0, 0.02, 1, 0.98))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_curves_csv(path, frames, raw, fitted, truth=None):
    names = ("mouth", "eye_l", "eye_r", "face", "brow")
    cols = [np.asarray(frames, float)[:, None], raw, fitted] + ([truth] if truth is not None else [])
    header = ["frame"] + [f"raw_{n}" for n in names] + [f"fd_{n}" for n in names] + \
        ([f"truth_{n}" for n in names] if truth is not None else [])
    np.savetxt(path, np.concatenate(cols, axis=1), delimiter=",", header=",".join(header), comments="",
               fmt="%.6g")
