"""Landmarks found on a head mesh, whatever its axes, size and turn (no bpy).

Two stages:

1. **Place a face on it.** A real face's surface (ICT-FaceKit's, :data:`TEMPLATE_FILE`, written by
   ``scripts/derive_face_template.py``: its mean over the training identities and their main modes, in
   the face frame) is fitted to the mesh's vertices by point-to-plane ICP with a similarity transform,
   from each of the 24 axis-aligned orientations at three sizes, so a head facing −Y with Z up, +Z with
   Y up, or turned, is found alike; the best start is refined, then the identity modes are fitted. The
   placed face gives every landmark to within the mesh's difference from a real face, and the face
   frame in which the second stage looks.
2. **Read the features** from the skin's front view in that frame (a depth image of the mesh's largest
   part, :data:`PIXEL` eye distances per pixel):

   - each eye's opening is where the skin is missing or falls away behind the lids (a hole, or a socket
     behind an eyeball): its outer end is the eye corner, its top and bottom at a third and two thirds
     across the lid middles (ICT's and FGNet's lid points);
   - a loose part behind an opening that is a sphere is the eyeball: its centre; otherwise the
     eyeball centre moves with the eye's points;
   - the nose tip is the frontmost skin near the placed one;
   - brows are hair, not shape: where the mesh carries its colour (a colour per vertex: Blender's side
     reads the material's base-colour texture or colour attribute), each brow is the dark band above
     the eye, its outer end P13/P14 and its middle P11/P12 on the band's centre line; elsewhere the
     placed face's brows stay (and are named as not confirmed);
   - the lip middles are read from the skin's profile down the midline (the slit between the lips, the
     upper lip's frontmost point, the lower lip's outline below its frontmost point); where the lips are
     split (two surfaces lying on each other, as the rig finds them), the slit is looked for at their
     seam's height, and the mouth corners go up or down with the lip middles; else the corners keep the
     placed face's points. Either way they are put onto the skin in front.

   Every point read is put onto the nearest skin vertex (the one nearest the placed face's depth among
   those within :data:`SNAP` of the point in the front view).

The jaw pivot is where the sample head has it in the face frame (:data:`JAW_IN_FACE`).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from .landmarks import LANDMARK_IDS, face_frame
from .pose import axis_angle

__all__ = ["FoundLandmarks", "TEMPLATE_FILE", "find_landmarks", "fit_sphere"]

TEMPLATE_FILE = Path(__file__).with_name("face_template.npz")
PIXEL = 0.01
"""Front-view pixel size, eye distances."""
VIEW_LO, VIEW_HI = np.array([-1.2, -1.1]), np.array([1.2, 1.3])
"""The front view's extent (u, v), eye distances about the nose tip."""
LIPS = ("P1", "P2", "P3", "P4")
"""The placed points put onto the front view's surface before they are snapped to a vertex."""
LIP_SEARCH = 0.12
"""How far up and down the face (eye distances) from the placed lip middles their profile is read."""
SLIT_SEARCH = 0.07
"""How far from the placed lip middles' midpoint (eye distances) the slit is looked for."""
LIP_REACH = 0.1
"""The farthest a lip's frontmost point lies from the slit (eye distances; 0.02–0.08 on the faces the
constants were chosen on): beyond it the skin coming forward is the chin's or the nose's."""
SLIT_WIDTH = 0.04
"""How far up and down (eye distances) the mouth's slit is a notch in the profile."""
SEAM_SEARCH = 0.25
"""How far up and down from the placed lip middles' midpoint (eye distances) a seam between split lips
is looked for."""
SEAM_MIDLINE = 0.04
"""The seam's pairs within this of the midline (eye distances) give its height there."""
SEAM_SLIT = 0.03
"""Where the lips are split, the slit's notch is looked for within this of the seam's height (eye
distances): the seam lies inside the mouth, behind the notch the front view sees."""
LOWER_LIP_BELOW_FRONT = 0.06
"""The lower lip's middle point (its outline, ICT's landmark 57) lies this far below the lower lip's
frontmost point on the midline, eye distances (chosen on faces sampled from ICT's identities, seeds
0–11, where it is 0.04–0.07 on all but one; the upper lip's middle is its frontmost point)."""
SNAP = 0.03
"""Radius in the front view within which a point is put onto a skin vertex, eye distances."""
SNAP_DEPTH = 0.3
"""… and within this of the placed face's depth (not a vertex behind it, at the back of the head)."""
OPENING_DEPTH = 0.15
"""Skin this far behind the skin around an eye (eye distances), or none, is the eye's opening."""
NOT_A_FACE = 0.15
"""A placed face farther from the mesh's vertices than this (median over its points, eye distances) is no
fit at all (bench/bench_landmarks.py prints it for every head); a ball or an egg fits closer, and is told
by its nose (:data:`NOSE_OUT`)."""
JAW_IN_FACE = (0.0, 0.272, -1.194)
"""The jaw pivot in the face frame: where the sample head has it (in front of the ear, below the eyes)."""
EYES = {"L": ("P5", "P7", "P9", "EYE_L"), "R": ("P6", "P8", "P10", "EYE_R")}
"""Each eye's upper and lower lid middle, outer corner and eyeball centre."""
STRETCH_MAX = 1.3
"""The most a face's axes may stretch against each other in the placement."""
YAWS = (0.0, -0.5, 0.5)
"""Starting turns about the face's up axis, radians (a head turned 25° or more to either side)."""
PLACE_VERTICES = 30000
"""The placement fits to about this many of the mesh's vertices at most (every k-th)."""
KEEP_STARTS = 4
"""The best starts that are refined in full (a turned head can rank its right start second)."""
BROW_DARK = 0.3
"""Skin darker than the window's median by this share (luminance in linear light, smoothed by
:data:`BROW_SMOOTH`) may be brow; where it makes a band across the face, the band is the brow."""
BROW_END = 0.3
"""The brow ends where the skin on its centre line is darker than this share of the band's median
darkness (a brow's hairs thin out toward its ends)."""
BROW_MIDDLE = 0.55
"""The brow's middle point lies this share of the way from its inner end to its outer one (a brow's
arch stands a little outside its middle)."""
BROW_INSET = 0.5
"""The outer end's point lies this share of the band's half height inside where the band ends."""
BROW_SMOOTH = 1.5
"""Hairs and the gaps between them are smoothed into one band over this many pixels (Gaussian sigma)."""
BROW_MIN_WIDTH = 0.25
"""A dark band narrower than this across the face (eye distances) is no brow (a mole, a freckle)."""
BROW_REACH = 0.25
"""The brow's ends may lie this far from the placed face's (eye distances): farther, the band is taken as
something else (hair, a frame of glasses) and the placed face's brow stays."""
BROW_CHOSEN_ON = "the sample head (latlong) and ICT's neutral painted as scripts/film_ict.py paints it"
"""Where the ``BROW_*`` constants were chosen; bench/bench_landmarks.py reports the second mesh and the
sampled faces, painted alike, apart."""
NOSE_OUT = 0.06
"""A face's nose tip stands out at least this far from the smooth surface around it (eye distances); a
ball's or an egg's "nose" does not."""
SIZES = (0.30, 0.36, 0.42)
"""Starting sizes: the eye distance as a share of the mesh's width across the face."""


@dataclass(frozen=True)
class FoundLandmarks:
    """What :func:`find_landmarks` found.

    Attributes
    ----------
    landmarks : dict id → (3,) float, every id of :data:`.landmarks.LANDMARK_IDS`, in the mesh's space.
    unsure : tuple of str
        Ids whose place no feature of the mesh confirmed (the brows; the eye's where no opening shows):
        check these first. The lips are the template's too, put onto the skin, which holds them.
    fit_error : float
        Median distance of the placed face from the mesh, eye distances.
    notes : tuple of str
        What a user should know (which feature was not found, and why).
    """

    landmarks: dict
    unsure: tuple
    fit_error: float
    notes: tuple


@lru_cache(maxsize=1)
def _template():
    with np.load(TEMPLATE_FILE) as z:
        ids = [str(k) for k in z["landmark_ids"]]
        return (z["points"].astype(np.float64), z["normals"].astype(np.float64), z["modes"].astype(np.float64),
                dict(zip(ids, z["landmarks"].astype(np.float64))), ids)


def _rotations() -> list[np.ndarray]:
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            r = np.zeros((3, 3))
            r[range(3), perm] = signs
            if np.linalg.det(r) > 0:
                out.append(r)
    return out


class _Placement:
    """``y = s R (a ⊙ x) + t`` from the template's face frame into the mesh's space: a similarity after a
    stretch ``a`` along the face's own axes (across, up, out), for faces longer, wider or flatter than
    the template's."""

    def __init__(self, s, r, t, a=(1.0, 1.0, 1.0)):
        self.s, self.r, self.t, self.a = float(s), np.asarray(r, float), np.asarray(t, float), np.asarray(a, float)

    def apply(self, x):
        return self.s * (np.asarray(x) * self.a) @ self.r.T + self.t

    def normals(self, n):
        m = (np.asarray(n) / self.a) @ self.r.T
        return m / np.linalg.norm(m, axis=-1, keepdims=True)


def _icp(tree, verts, x, normals, pl: _Placement, iterations: int, stretch: bool = False, keep: float = 0.8):
    """Point-to-plane ICP of template points ``x`` (normals ``normals``) onto the mesh, the worst fifth
    of the pairs left out at each step; with ``stretch`` the face's axes scale apart (else together).
    Returns the refined placement and the median distance left, in eye distances (inf if it
    collapsed)."""
    for _ in range(iterations):
        y = pl.apply(x)
        d, k = tree.query(y)
        m = d <= np.quantile(d, keep)
        z, ym, n = verts[k[m]], y[m], pl.normals(normals[m])
        c = ym.mean(axis=0)
        axes = pl.s * x[m] * pl.a                                  # (M, 3): each axis's part of y − t
        along = np.einsum("mj,ij,mi->mj", axes, pl.r, n)           # n · (s a_j x_j R[:, j])
        grow = along if stretch else along.sum(axis=1, keepdims=True)
        a = np.concatenate([np.cross(ym - c, n), n, grow], axis=1)
        step = np.linalg.lstsq(a, ((z - ym) * n).sum(axis=1), rcond=None)[0]
        if not (np.all(np.isfinite(step)) and np.all(np.abs(step[6:]) < 0.5)):
            return pl, np.inf
        rw = axis_angle(step[:3])
        if stretch:                      # the axes apart, their ratios held within STRETCH_MAX
            a_new = pl.a * (1.0 + step[6:])
            size = np.cbrt(np.prod(a_new))
            s_new, a_new = pl.s, size * np.clip(a_new / size, 1 / STRETCH_MAX, STRETCH_MAX)
        else:
            s_new, a_new = pl.s * (1.0 + step[6]), pl.a
        pl = _Placement(s_new, rw @ pl.r, rw @ (pl.t - c) + c + step[3:6], a_new)
    d, _ = tree.query(pl.apply(x))
    return pl, float(np.median(d) / (pl.s * np.cbrt(np.prod(pl.a))))


def _place(verts: np.ndarray, tree):
    """The template placed on the mesh: (placement, fitted landmarks, error)."""
    pts, nrm, modes, lms, ids = _template()
    centre = np.median(verts, axis=0)
    coarse = slice(None, None, 8)
    starts = []
    for r in (a @ axis_angle(np.array([0.0, yaw, 0.0])) for a in _rotations() for yaw in YAWS):
        across, out = r @ [1.0, 0.0, 0.0], r @ [0.0, 0.0, 1.0]
        width = float(np.ptp(verts @ across))
        front = float((verts @ out).max())
        for share in SIZES:
            s = share * width
            t = centre - (centre @ out) * out + front * out - s * r @ [*pts[:, :2].mean(axis=0), pts[:, 2].max()]
            starts.append(_icp(tree, verts, pts[coarse], nrm[coarse], _Placement(s, r, t), 5))
    # The starts that came nearest go on, fewer and longer at each round, the last with every point.
    for keep, every, steps in ((12, 4, 12), (KEEP_STARTS, 1, 20)):
        starts = sorted(starts, key=lambda se: se[1])[:keep]
        starts = [_icp(tree, verts, pts[::every], nrm[::every], pl, steps) for pl, _ in starts]
    # Only the winner's axes stretch apart: stretched, wrong starts on a smooth head can come as near as
    # the right one.
    pl, err = _icp(tree, verts, pts, nrm, min(starts, key=lambda se: se[1])[0], 10, stretch=True)
    n = len(pts)
    b = np.zeros(len(modes))
    x = pts
    for _ in range(6):                 # identity modes, then the pose again
        d, k = tree.query(pl.apply(x))
        m = d <= np.quantile(d, 0.8)
        target = ((verts[k] - pl.t) @ pl.r) / (pl.s * pl.a)
        a = modes[:, :n][:, m].reshape(len(modes), -1).T
        rhs = (target - pts)[m].ravel()
        b = np.linalg.solve(a.T @ a + 1e-3 * np.eye(len(b)) * len(rhs), a.T @ rhs)
        x = pts + np.tensordot(b, modes[:, :n], 1)
        pl, err = _icp(tree, verts, x, nrm, pl, 3, stretch=True)
    lm = {k: lms[k] + np.tensordot(b, modes[:, n + i], 1) for i, k in enumerate(ids)}
    return pl, lm, err


def _triangle_samples(q, tris, step, values=None):
    """Points on every triangle of ``tris`` (vertices ``q``), at most ``step`` apart in (u, v), in batches
    of triangles cut alike; with per-vertex ``values`` (N,), each batch as (points, the values
    interpolated there)."""
    a, b, c = q[tris[:, 0]], q[tris[:, 1]], q[tris[:, 2]]
    ext = np.max([np.linalg.norm((b - a)[:, :2], axis=1), np.linalg.norm((c - a)[:, :2], axis=1),
                  np.linalg.norm((c - b)[:, :2], axis=1)], axis=0)
    n = np.clip(np.ceil(ext / step).astype(int), 1, 64)
    for m in np.unique(n):
        sel = np.nonzero(n == m)[0]
        i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij")
        ok = i + j <= m
        bary = np.stack([1 - (i[ok] + j[ok]) / m, i[ok] / m, j[ok] / m], axis=1)        # (K, 3)
        p = np.einsum("kc,tcd->tkd", bary, np.stack([a[sel], b[sel], c[sel]], axis=1))
        if values is None:
            yield p.reshape(-1, 3)
        else:
            yield p.reshape(-1, 3), np.einsum("kc,tc->tk", bary, values[tris[sel]]).ravel()


class _FrontView:
    """The skin seen from the front of the placed face: its depth w (the frontmost in each pixel; −inf
    where there is none) and, given a luminance per vertex, the frontmost skin's luminance (NaN where
    there is none)."""

    def __init__(self, q, tris, luminance=None):
        self.w = int(np.ceil((VIEW_HI[0] - VIEW_LO[0]) / PIXEL))
        self.h = int(np.ceil((VIEW_HI[1] - VIEW_LO[1]) / PIXEL))
        lo, hi = np.minimum(np.minimum(q[tris[:, 0]], q[tris[:, 1]]), q[tris[:, 2]]), \
            np.maximum(np.maximum(q[tris[:, 0]], q[tris[:, 1]]), q[tris[:, 2]])
        tris = tris[np.all((lo[:, :2] < VIEW_HI) & (hi[:, :2] > VIEW_LO), axis=1)]
        depth = np.full(self.w * self.h, -np.inf)
        shade = np.full(self.w * self.h, np.nan)
        for batch in _triangle_samples(q, tris, 0.5 * PIXEL, luminance):
            p, lum = batch if luminance is not None else (batch, None)
            x = ((p[:, 0] - VIEW_LO[0]) / PIXEL).astype(int)
            y = ((VIEW_HI[1] - p[:, 1]) / PIXEL).astype(int)
            ok = np.nonzero((x >= 0) & (x < self.w) & (y >= 0) & (y < self.h))[0]
            ok = ok[np.argsort(p[ok, 2])]                # the last write of a pixel wins: the frontmost
            flat, z = y[ok] * self.w + x[ok], p[ok, 2]
            nearer = z > depth[flat]
            depth[flat[nearer]] = z[nearer]
            if lum is not None:
                shade[flat[nearer]] = lum[ok][nearer]
        self.depth = depth.reshape(self.h, self.w)
        self.shade = None if luminance is None else shade.reshape(self.h, self.w)

    @staticmethod
    def pixel(q):
        return (q[0] - VIEW_LO[0]) / PIXEL, (VIEW_HI[1] - q[1]) / PIXEL

    @staticmethod
    def face(col, row):
        return np.array([VIEW_LO[0] + (col + 0.5) * PIXEL, VIEW_HI[1] - (row + 0.5) * PIXEL])

    def window(self, centre, half_w, half_h):
        cx, cy = self.pixel(centre)
        c0, r0 = max(0, int(cx - half_w / PIXEL)), max(0, int(cy - half_h / PIXEL))
        c1, r1 = min(self.w, int(cx + half_w / PIXEL)), min(self.h, int(cy + half_h / PIXEL))
        return slice(r0, r1), slice(c0, c1)


def _parts(n: int, tris: np.ndarray) -> np.ndarray:
    """The connected part of each vertex (all 0 for a mesh of one part)."""
    from .rigdef import _parts as connected

    found = connected(n, np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]]]))
    return np.zeros(n, np.int64) if found is None else found[1]


def _eyeballs(q, parts, skin) -> list[tuple[np.ndarray, np.ndarray]]:
    """The loose parts that are spheres no larger than an eye region: (centre of the sphere, mean of the
    part's vertices) each, face coordinates."""
    from .rigdef import part_members

    out = []
    for k, members in enumerate(part_members(parts)):
        if k == skin or len(members) < 20:
            continue
        pv = q[members]
        if np.ptp(pv, axis=0).max() > 0.6:
            continue
        centre, _, spread = fit_sphere(pv)
        if spread < 0.1:
            out.append((centre, pv.mean(axis=0)))
    return out


def fit_sphere(p: np.ndarray):
    """Least-squares sphere through points: (centre, radius, spread of the distances / radius)."""
    a = np.c_[2 * p, np.ones(len(p))]
    sol = np.linalg.lstsq(a, (p ** 2).sum(axis=1), rcond=None)[0]
    c = sol[:3]
    r = float(np.sqrt(max(sol[3] + c @ c, 1e-30)))
    return c, r, float(np.std(np.linalg.norm(p - c, axis=1)) / r)


def _eye(view: _FrontView, balls, placed, side, notes):
    """The eye's points read from its opening in the front view (face coordinates), or {} if none."""
    from scipy import ndimage

    up, low, corner, ball = EYES[side]
    rows, cols = view.window(0.5 * (placed[up] + placed[low]), 0.35, 0.2)
    d = view.depth[rows, cols]
    around = d[np.isfinite(d)]
    if around.size == 0:
        notes.append(f"no skin around the {'left' if side == 'L' else 'right'} eye")
        return {}
    opening = ~np.isfinite(d) | (d < _smooth_skin(view, rows, cols) - OPENING_DEPTH)
    opening = ndimage.binary_opening(opening)
    blobs, n = ndimage.label(opening)
    if n == 0:
        notes.append(f"no opening of the {'left' if side == 'L' else 'right'} eye (closed lids?)")
        return {}
    idx = range(1, n + 1)
    sizes = np.asarray(ndimage.sum(opening, blobs, idx))
    centres = np.array(ndimage.center_of_mass(opening, blobs, idx))
    mid = np.array([0.5 * d.shape[0], 0.5 * d.shape[1]])
    score = np.linalg.norm(centres - mid, axis=1) / mid[0] - np.log(sizes / sizes.max())
    r, c = np.nonzero(blobs == int(np.argmin(score)) + 1)
    r, c = r + rows.start, c + cols.start
    outward = 1 if side == "L" else -1                    # the subject's left is +u
    inner, outer = (c.min(), c.max()) if side == "L" else (c.max(), c.min())
    at = r[c == outer]
    got = {corner: view.face(outer + 0.5 * outward, 0.5 * (at.min() + at.max()))}
    tops, bottoms = [], []
    for f in (1 / 3, 2 / 3):
        col = int(round(inner + f * (outer - inner)))
        at = r[c == col]
        if at.size:
            tops.append(view.face(col, at.min() - 0.5))
            bottoms.append(view.face(col, at.max() + 0.5))
    if tops:
        got[up], got[low] = np.mean(tops, axis=0), np.mean(bottoms, axis=0)
    got = {k: np.r_[v, placed[k][2]] for k, v in got.items()}
    lo, hi = view.face(c.min(), r.max()), view.face(c.max(), r.min())
    for centre, mean in balls:                    # a sphere behind the opening is its eyeball
        if np.all(centre[:2] > lo) and np.all(centre[:2] < hi) and centre[2] < got[corner][2]:
            got[ball] = mean
    return got


BROWS = {"L": ("P11", "P13", "P5"), "R": ("P12", "P14", "P6")}
"""Each brow's middle and outer end, and the upper lid below it."""


def _brow(view: _FrontView, placed, lid, side) -> dict:
    """The brow's middle and outer end read from the front view's luminance (face coordinates), or {}
    where no brow is seen near the placed one.

    In a window from just above the upper lid ``lid`` to a third of an eye distance above the placed
    brow, from the midline to beyond its placed outer end, the brow is the band of skin darker
    than the window's median by :data:`BROW_DARK` that is wide, not tall, and lies nearest the placed
    brow's line. Its centre line (a parabola through the band's darkest rows) is followed both ways
    while the skin on it stays darker than half the band's median darkness: the brow fades out at its
    ends, and is taken to end where it is half as dark. The outer end is there, the middle halfway
    between the ends (ICT's and FGNet's points)."""
    from scipy import ndimage

    mid_id, end_id, _ = BROWS[side]
    outward = 1 if side == "L" else -1
    mid, end = placed[mid_id], placed[end_id]
    u0, u1 = sorted((0.0, end[0] + outward * BROW_REACH))
    v0, v1 = lid[1] + 0.03, max(mid[1], end[1]) + 0.3
    c0, r0 = (int(x) for x in view.pixel(np.array([u0, v1])))
    c1, r1 = (int(np.ceil(x)) for x in view.pixel(np.array([u1, v0])))
    c0, r0, c1, r1 = max(c0, 0), max(r0, 0), min(c1, view.w), min(r1, view.h)
    lum = view.shade[r0:r1, c0:c1]
    seen = np.isfinite(lum)
    if seen.sum() < 50 or not np.nanmedian(lum) > 0:
        return {}
    skin = np.nanmedian(lum)
    # Hairs and the gaps between them smoothed into one band (over a fifth of a brow's height).
    dark = 1.0 - ndimage.gaussian_filter(np.where(seen, lum, skin), BROW_SMOOTH) / skin
    dark[~seen] = 0.0
    band = ndimage.binary_opening(ndimage.binary_closing(dark > BROW_DARK, np.ones((1, 5), bool)))
    blobs, n = ndimage.label(band)
    best, best_cost = None, np.inf
    ends = sorted([(mid[0], mid[1]), (end[0], end[1])])
    for i in range(1, n + 1):
        r, c = np.nonzero(blobs == i)
        uv = view.face(c + c0, r + r0)
        width, height = np.ptp(uv[0]) + PIXEL, np.ptp(uv[1]) + PIXEL
        if width < BROW_MIN_WIDTH or height > width:
            continue                                  # a speck, or hair at the side or above
        line = np.interp(uv[0], [ends[0][0], ends[1][0]], [ends[0][1], ends[1][1]])
        cost = np.median(np.abs(uv[1] - line))
        if cost < best_cost:
            best, best_cost = (r, c), cost
    if best is None:
        return {}
    r, c = best
    cols = np.unique(c)
    rows = np.array([r[c == k][np.argmax(dark[r[c == k], k])] for k in cols], dtype=np.float64)
    deg = 2 if len(cols) >= 8 else 1
    fit = np.polyfit(cols, rows, deg)
    # Darkness along the line, each column's darkest within two pixels of it.
    every = np.arange(dark.shape[1])
    on = np.clip(np.round(np.polyval(fit, every)).astype(int), 0, dark.shape[0] - 1)
    along = np.max([dark[np.clip(on + d, 0, dark.shape[0] - 1), every] for d in range(-2, 3)], axis=0)
    half = BROW_END * np.median(along[cols])
    start = int(cols[np.argmax(along[cols])])

    def walk(step):
        k = start
        while 0 <= k + step < len(every) and along[k + step] >= half:
            k += step
        if not 0 <= k + step < len(every):
            return None                               # the brow runs out of the window
        return k + step * (along[k] - half) / max(along[k] - along[k + step], 1e-9)

    outer, inner = walk(outward), walk(-outward)
    if outer is None:
        return {}                                     # no end seen: into the hair at the side?
    if inner is None:
        inner = 0 if side == "L" else len(every) - 1  # brows that meet: the inner end at the midline
    # The end's point sits inside its tip by a share of the band's half height over its outer third (a
    # brow's end is rounded or fades; the point is where its hairs still make the band).
    third = cols[np.abs(cols - outer) <= abs(outer - inner) / 3]
    half_height = 0.5 * np.median([np.count_nonzero(c == k) for k in third]) if third.size else 0.0
    outer = outer - outward * BROW_INSET * half_height
    got = {}
    for k, col in ((end_id, outer), (mid_id, inner + BROW_MIDDLE * (outer - inner))):
        got[k] = view.face(col + c0, np.polyval(fit, col) + r0)
    if np.linalg.norm(got[end_id] - end[:2]) > BROW_REACH or np.linalg.norm(got[mid_id] - mid[:2]) > BROW_REACH:
        return {}
    out = {}
    for k, uv in got.items():
        cc, rr = (int(x) for x in view.pixel(uv))
        if 0 <= rr < view.h and 0 <= cc < view.w and np.isfinite(view.depth[rr, cc]):
            out[k] = np.r_[uv, view.depth[rr, cc]]
    return out


def _seam_height(q, tris, skin_v, placed) -> float | None:
    """The height (v) at the face's midline of the seam between split lips, where the mesh has one: lips
    made as two surfaces lying on each other show as vertex pairs nearer than ``rigdef.SEAM_GAP`` that
    the mesh does not join by a short path (as the rig finds them). None for fused lips, or a seam that
    does not cross the midline near the placed mouth."""
    from .rigdef import SEAM_GAP, _seam_pairs

    u = 0.5 * (placed["P1"][0] + placed["P2"][0])
    mid = 0.5 * (placed["P1"][1] + placed["P2"][1])
    half = 0.5 * abs(placed["P3"][0] - placed["P4"][0])
    f = q[skin_v]
    zone = skin_v[(np.abs(f[:, 0] - u) < half) & (np.abs(f[:, 1] - mid) < SEAM_SEARCH)
                  & (f[:, 2] > min(placed["P3"][2], placed["P4"][2]) - 0.3)]
    if zone.size < 2:
        return None
    e = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    pairs = _seam_pairs(q, np.unique(e, axis=0), zone, SEAM_GAP)
    if len(pairs) == 0:
        return None
    m = 0.5 * (q[zone[pairs[:, 0]]] + q[zone[pairs[:, 1]]])
    near = m[np.abs(m[:, 0] - u) < SEAM_MIDLINE]
    return float(np.median(near[:, 1])) if len(near) >= 3 else None


def _lip_middles(view: "_FrontView", placed, seam=None) -> dict:
    """The lip middles P1, P2 read from the skin's profile down the face's midline: the mouth's slit is
    the sharpest notch (or a gap) within :data:`SLIT_SEARCH` of the placed lip middles' midpoint (or,
    where the lips are split, within :data:`SEAM_SLIT` of the seam's height ``seam``), the upper lip's
    middle the frontmost point climbing up from it, the lower lip's outline
    :data:`LOWER_LIP_BELOW_FRONT` below the frontmost point climbing down. Returns the points found
    (none where the profile shows no slit between two lips)."""
    u = 0.5 * (placed["P1"][0] + placed["P2"][0])
    c = int(view.pixel(np.array([u, 0.0]))[0])
    top, bottom = placed["P1"][1] + LIP_SEARCH, placed["P2"][1] - LIP_SEARCH
    if seam is not None:
        top, bottom = max(top, seam + LIP_SEARCH), min(bottom, seam - LIP_SEARCH)
    r0, r1 = int(view.pixel(np.array([u, top]))[1]), int(view.pixel(np.array([u, bottom]))[1])
    if not (0 <= c < view.w and 0 <= r0 < r1 <= view.h):
        return {}
    depth = view.depth[r0:r1, c]
    rows = np.arange(r0, r1)
    y = view.face(np.full(len(rows), c), rows)[1]
    between = (np.abs(y - 0.5 * (placed["P1"][1] + placed["P2"][1])) <= SLIT_SEARCH if seam is None
               else np.abs(y - seam) <= SEAM_SLIT)
    if not between.any():
        return {}
    # The slit is the sharpest notch (deepest below the skin on both sides within SLIT_WIDTH), not the
    # deepest point: the fold between the lower lip and the chin lies deeper on many faces, but wide.
    k = max(1, int(round(SLIT_WIDTH / PIXEL)))
    d = np.where(np.isfinite(depth), depth, -1e9)
    notch = np.array([min(d[max(0, i - k):i + 1].max(), d[i:i + k + 1].max()) - d[i] for i in range(len(d))])
    slit = int(np.flatnonzero(between)[np.argmax(notch[between])])
    reach = int(round(LIP_REACH / PIXEL))

    def climb(i, step):
        """From the slit up (step −1) or down (+1): past a gap, then on while the skin comes forward, at
        most LIP_REACH: the lip's frontmost point (not the nose's or the chin's farther on)."""
        start = i
        while 0 <= i + step < len(depth) and not np.isfinite(depth[i]):
            i += step
        while (0 <= i + step < len(depth) and abs(i + step - start) <= reach and np.isfinite(depth[i + step])
               and depth[i + step] >= depth[i]):
            i += step
        return i

    i1, i2 = climb(slit, -1), climb(slit, 1)
    if not (np.isfinite(depth[i1]) and np.isfinite(depth[i2]) and i1 < slit < i2
            and 0 < i1 and i2 < len(depth) - 1):
        return {}                                     # no slit between two lips: keep the placed ones
    out = {"P1": np.array([u, y[i1], depth[i1]])}
    y2 = y[i2] - LOWER_LIP_BELOW_FRONT
    r2 = int(view.pixel(np.array([u, y2]))[1])
    if 0 <= r2 < view.h and np.isfinite(view.depth[r2, c]):
        out["P2"] = np.array([u, y2, view.depth[r2, c]])
    return out


def _quadric(uv):
    return np.c_[np.ones(len(uv)), uv, uv ** 2, uv[:, 0] * uv[:, 1]]


def _smooth_skin(view: _FrontView, rows, cols) -> np.ndarray:
    """A quadric fitted to the front view's depth in a window, the pixels far behind it left out (twice),
    evaluated at every pixel: the skin as it would be without the openings."""
    yy, xx = np.mgrid[rows, cols]
    a = _quadric(np.stack(view.face(xx.ravel(), yy.ravel()), axis=1))
    d = view.depth[rows, cols].ravel()
    use = np.isfinite(d)
    fit = np.zeros(a.shape[1])
    for _ in range(3):
        if use.sum() < a.shape[1]:
            break
        fit = np.linalg.lstsq(a[use], d[use], rcond=None)[0]
        use = np.isfinite(d) & (d > a @ fit - 0.5 * OPENING_DEPTH)
    return (a @ fit).reshape(yy.shape)


def _standing_out(view: _FrontView, centre, inner: float = 0.3, outer: float = 0.6) -> float:
    """How far ``centre`` (face coordinates) stands in front of a quadric fitted to the front view in a
    ring around it (eye distances)."""
    rows, cols = view.window(centre, outer, outer)
    yy, xx = np.mgrid[rows, cols]
    uv = np.stack(view.face(xx.ravel(), yy.ravel()), axis=1) - centre[:2]
    d = view.depth[rows, cols].ravel()
    r = np.linalg.norm(uv, axis=1)
    ring = np.isfinite(d) & (r > inner) & (r < outer)
    if ring.sum() < 20:
        return float("nan")                   # no skin around it: nothing to stand out of
    a = _quadric(uv)
    fit = np.linalg.lstsq(a[ring], d[ring], rcond=None)[0]
    return float(centre[2] - fit[0])


def find_landmarks(vertices, triangles, colours=None) -> FoundLandmarks:
    """Every landmark of a head mesh (see the module docstring).

    Parameters
    ----------
    vertices : (N, 3) float
        Vertex positions; any axes, units and turn.
    triangles : (T, 3) int
        The mesh's triangles (its polygons split into triangles).
    colours : (N, 3) or (N, 4) float, optional
        The skin's colour at each vertex, linear RGB(A) (its texture seen at the vertex, or its colour
        attribute): the brows are read from it. Without it they follow the placed face.

    Raises
    ------
    ValueError
        Not finite (N, 3) positions, triangles out of range, a flat mesh, or no face shape on it.
    """
    from scipy.spatial import cKDTree

    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) < 4 or not np.all(np.isfinite(v)):
        raise ValueError(f"the vertices must be finite (N, 3) positions with N ≥ 4, got {v.shape}")
    tris = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    if len(tris) == 0 or tris.min() < 0 or tris.max() >= len(v):
        raise ValueError("the mesh has no faces, or faces that name vertices it does not have")
    luminance = None
    if colours is not None:
        col = np.asarray(colours, dtype=np.float64)
        if col.ndim != 2 or len(col) != len(v) or col.shape[1] not in (3, 4):
            raise ValueError(f"the colours must be one RGB or RGBA per vertex ({len(v)}), got {col.shape}")
        luminance = col[:, :3] @ (0.2126, 0.7152, 0.0722)
        if not np.all(np.isfinite(luminance)):
            raise ValueError("the colours must be finite")
    spread = np.linalg.svd(v - v.mean(axis=0), compute_uv=False)
    if not spread[2] > 1e-6 * spread[0]:
        raise ValueError("the mesh is flat: no head to place landmarks on")
    search = v[::max(1, len(v) // PLACE_VERTICES)]       # a dense mesh's every vertex adds time, not fit
    pl, lm, err = _place(search, cKDTree(search))
    if not np.isfinite(err):
        raise ValueError(f"the mesh shows no face (a face fitted to its {len(v)} vertices collapses)")
    if not err <= NOT_A_FACE:
        raise ValueError(f"the mesh shows no face (the closest real face stays {err:.2f} eye distances from it, "
                         f"a head's within {NOT_A_FACE})")
    placed_world = {k: pl.apply(x) for k, x in lm.items()}
    frame = face_frame(placed_world)
    q = frame.to_face(v)
    placed = {k: frame.to_face(x) for k, x in placed_world.items()}
    parts = _parts(len(v), tris)
    skin = int(np.bincount(parts).argmax())
    skin_tris = tris[parts[tris[:, 0]] == skin]
    view = _FrontView(q, skin_tris, luminance)
    notes: list[str] = []
    got: dict = {}
    balls = _eyeballs(q, parts, skin)
    for side in EYES:
        eye = _eye(view, balls, placed, side, notes)
        got.update(eye)
        up, low, corner, ball = EYES[side]
        if ball not in got and eye:
            got[ball] = placed[ball] + np.mean([eye[k] - placed[k] for k in (up, low, corner) if k in eye], axis=0)
    rows, cols = view.window(placed["N"], 0.15, 0.15)
    d = np.where(np.isfinite(view.depth[rows, cols]), view.depth[rows, cols], -np.inf)
    if np.isfinite(d).any():
        r, c = np.unravel_index(int(np.argmax(d)), d.shape)
        got["N"] = np.r_[view.face(c + cols.start, r + rows.start), d[r, c]]
    brows_read = []
    if view.shade is not None:
        for side in BROWS:
            lid = got.get(BROWS[side][2], placed[BROWS[side][2]])
            brow = _brow(view, placed, lid, side)
            got.update(brow)
            if brow:
                brows_read.append("left" if side == "L" else "right")
    out = {**placed, **got}
    seam = _seam_height(q, skin_tris, np.unique(skin_tris), placed)
    lips = _lip_middles(view, placed, seam)
    out.update(lips)
    if seam is not None and len(lips) == 2:
        # The split lips' seam confirms where the mouth is: the corners go up or down with the lip middles.
        shift = 0.5 * (lips["P1"][1] - placed["P1"][1] + lips["P2"][1] - placed["P2"][1])
        for k in ("P3", "P4"):
            out[k] = out[k] + np.array([0.0, shift, 0.0])
    bump = _standing_out(view, out["N"])
    if not bump >= NOSE_OUT:
        raise ValueError(f"the mesh shows no face (where a nose would be, nothing stands out of the surface "
                         f"around it: {bump:.2f} eye distances, where a nose stands out {NOSE_OUT} or more)")
    skin_v = np.unique(skin_tris)
    flat = cKDTree(q[skin_v, :2])
    for k in LANDMARK_IDS:
        if k in ("EYE_L", "EYE_R", "JAW"):
            continue
        if k in LIPS:
            # The lips are the skin seen from the front: at the front view's depth there, not the placed
            # face's (lips that stand farther out than the template's would otherwise put the point on
            # the inner lip, behind them).
            c, r = (int(x) for x in view.pixel(out[k]))
            if 0 <= r < view.h and 0 <= c < view.w and np.isfinite(view.depth[r, c]):
                out[k] = np.r_[out[k][:2], view.depth[r, c]]
        cand = q[skin_v[flat.query_ball_point(out[k][:2], SNAP)]].reshape(-1, 3)
        cand = cand[np.abs(cand[:, 2] - out[k][2]) < SNAP_DEPTH]      # not a vertex at the back of the head
        if len(cand):
            out[k] = cand[np.argmin(np.abs(cand[:, 2] - out[k][2]))]
    out["JAW"] = np.asarray(JAW_IN_FACE, dtype=np.float64)
    unsure = tuple(k for k in LANDMARK_IDS if k not in got and k not in ("P1", "P2", "P3", "P4", "JAW"))
    if brows_read:
        notes.append(f"the {' and '.join(brows_read)} brow{'s' if len(brows_read) == 2 else ''} read from the "
                     "mesh's colour")
    if len(brows_read) < 2:
        which = "brows" if not brows_read else ("right brow" if brows_read == ["left"] else "left brow")
        why = ("the mesh has no colour" if view.shade is None
               else "its colour shows no dark band there")
        notes.append(f"the {which} follow{'' if which == 'brows' else 's'} a real face's proportions ({why}; "
                     "brows are hair, not shape): check them")
    world = {k: frame.to_object(x) for k, x in out.items()}
    return FoundLandmarks(world, unsure, float(err), tuple(notes))
