"""A procedural human head: the project's own sample face, made from nothing but code.

The head is a smooth signed-distance model (ellipsoids, round cones, smooth unions) sampled by rays
from a point inside it, so the mesh is a star-shaped surface with a grid that is denser over the
face. On that surface:

- the mouth slit lies on one grid row; its vertices are split between the corners, so the lips are
  separate and the mouth opens without tearing (``topology="latlong"``);
- the eye openings are cut out over separate eyeballs, two grid rows running exactly along each
  opening's margins and meeting in one corner vertex, so the lids (the skin around the opening, lying on a shell just outside the eyeball) can close over
  the eyeball;
- a mouth cavity with upper and lower teeth sits behind the lips (part of the mesh, excluded from the
  muscles, the lower half following the jaw);
- colour per vertex: skin with freckle-like detail, lips, brows, lashes, nostrils, hair — enough for
  a tracker to follow the face in a rendered video.

The landmarks (:mod:`facedrive_addon.core.landmarks`) are known exactly from the model.

``topology="ico"`` makes a second, differently built mesh of the same kind of head (subdivided
icosahedron, triangles, a different density, fused lips): it shows that one rig definition fits
meshes of any topology.

Object space, metres; the face looks toward −Y, the subject's left is +X, Z is up.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["HeadParams", "HeadMesh", "make_head", "make_eyeballs"]


# --- signed distance primitives (negative inside) ----------------------------------------------

def _ellipsoid(p, c, r):
    q = (p - np.asarray(c)) / np.asarray(r)
    return (np.linalg.norm(q, axis=-1) - 1.0) * min(r)


def _sphere(p, c, r):
    return np.linalg.norm(p - np.asarray(c), axis=-1) - r


def _round_cone(p, a, b, ra, rb):
    a, b = np.asarray(a, float), np.asarray(b, float)
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    closest = a + t[..., None] * ab
    return np.linalg.norm(p - closest, axis=-1) - (ra + (rb - ra) * t)


def _capsule_z(p, c, z0, z1, r):
    q = p - np.asarray(c)
    z = np.clip(q[..., 2], z0, z1)
    return np.linalg.norm(np.stack([q[..., 0], q[..., 1], q[..., 2] - z], axis=-1), axis=-1) - r


def _smin(a, b, k):
    """Polynomial smooth minimum (union) with blend radius k."""
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def _ssub(a, b, k):
    """Smooth subtraction of b from a."""
    return -_smin(-a, b, k)


def _mirror_x(p):
    q = p.copy()
    q[..., 0] = np.abs(q[..., 0])
    return q


@dataclass(frozen=True)
class HeadParams:
    """Shape and mesh settings of the sample head.

    Lengths in metres. The defaults give an adult head with an outer-eye-corner distance of 9 cm.
    """

    topology: str = "latlong"          # "latlong" (quads, separate lips) | "ico" (triangles, fused lips)
    n_around: int = 176                # latlong: columns around the head
    n_down: int = 120                  # latlong: rows from the crown to the neck
    face_density: float = 3.0          # latlong: extra density over the face (1 = uniform)
    ico_level: int = 6                 # ico: subdivisions of the icosahedron
    eye_x: float = 0.031               # eyeball centres at (±eye_x, eye_y, eye_z)
    eye_y: float = -0.063
    eye_z: float = 0.028
    eye_radius: float = 0.0115
    lid_gap: float = 0.0012            # lid skin lies this far outside the eyeball
    fissure_half: float = 0.0148       # half-width of the eye opening
    fissure_up: float = 0.0058         # opening above / below the eye centre line
    fissure_down: float = 0.0042
    mouth_z: float = -0.045            # height of the lip contact line
    mouth_half: float = 0.0245         # half-width of the mouth
    upper_lip: float = 0.0085          # vermilion height of the upper / lower lip
    lower_lip: float = 0.0105
    nose_tip: tuple = (0.0, -0.104, -0.010)
    jaw_width: float = 0.047
    face_width: float = 0.055
    chin: tuple = (0.0, -0.064, -0.090)
    skin: tuple = (0.78, 0.56, 0.45)   # sRGB
    lips: tuple = (0.66, 0.33, 0.33)
    hair: tuple = (0.23, 0.15, 0.10)
    iris: tuple = (0.30, 0.42, 0.55)
    seed: int = 7


@dataclass
class HeadMesh:
    """A mesh as plain arrays.

    Attributes
    ----------
    vertices : (N, 3) float64, metres.
    faces : list of tuple of int — quads and triangles.
    colors : (N, 4) float32, linear RGBA per vertex.
    landmarks : dict id → (3,) float64 (:data:`facedrive_addon.core.landmarks.LANDMARK_IDS`).
    groups : dict name → (K,) int vertex indices (``"exclude"``: not for muscles — teeth, mouth).
    notes : list of str — facts about the mesh a user may need (e.g. fused lips).
    """

    vertices: np.ndarray
    faces: list
    colors: np.ndarray
    landmarks: dict
    groups: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def edges(self) -> np.ndarray:
        """(E, 2) int: the unique edges of the faces."""
        pairs = np.array([(f[k], f[(k + 1) % len(f)]) for f in self.faces for k in range(len(f))], dtype=np.int64)
        return np.unique(np.sort(pairs, axis=1), axis=0)


def _srgb_to_linear(c):
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


# --- the shape ----------------------------------------------------------------------------------

class _Shape:
    def __init__(self, hp: HeadParams):
        self.hp = hp
        self.eye_c = np.array([[hp.eye_x, hp.eye_y, hp.eye_z], [-hp.eye_x, hp.eye_y, hp.eye_z]])
        self.centre = np.array([0.0, -0.012, -0.005])

    def sdf(self, p):
        hp = self.hp
        m = _mirror_x(p)
        d = _ellipsoid(p, (0, 0.012, 0.036), (0.071, 0.095, 0.089))                      # cranium
        d = _smin(d, _ellipsoid(p, (0, -0.028, -0.018), (hp.face_width, 0.056, 0.078)), 0.02)  # face mass
        d = _smin(d, _ellipsoid(p, (0, -0.018, -0.066), (hp.jaw_width, 0.056, 0.042)), 0.02)   # jaw
        d = _smin(d, _ellipsoid(p, hp.chin, (0.021, 0.019, 0.017)), 0.015)                  # chin
        d = _smin(d, _ellipsoid(m, (0.043, -0.054, 0.004), (0.02, 0.019, 0.015)), 0.014)   # cheekbones
        d = _smin(d, _ellipsoid(p, (0, -0.064, 0.049), (0.056, 0.017, 0.013)), 0.012)       # brow ridge
        d = _smin(d, _ellipsoid(p, (0, -0.058, -0.046), (0.034, 0.029, 0.028)), 0.012)      # muzzle
        tip = np.asarray(hp.nose_tip)
        d = _smin(d, _round_cone(p, (0, -0.070, 0.030), tip + (0, 0.006, 0.002), 0.0055, 0.0095), 0.006)
        d = _smin(d, _sphere(p, tip + (0, 0.0065, 0.0), 0.0105), 0.004)                    # nose tip
        d = _smin(d, _ellipsoid(m, (0.0135, tip[1] + 0.016, tip[2] - 0.004), (0.0085, 0.0085, 0.0065)), 0.004)
        z = hp.mouth_z
        d = _smin(d, _ellipsoid(p, (0, -0.0755, z + 0.0045), (hp.mouth_half + 0.002, 0.0105, 0.0075)), 0.004)
        d = _smin(d, _ellipsoid(p, (0, -0.0745, z - 0.0058), (hp.mouth_half - 0.001, 0.0105, 0.0080)), 0.004)
        d = _ssub(d, _ellipsoid(p, (0, -0.086, z), (hp.mouth_half, 0.0105, 0.0009)), 0.0012)   # the slit
        d = _ssub(d, _sphere(m, (hp.eye_x, hp.eye_y - 0.012, hp.eye_z + 0.001), 0.0165), 0.006)  # sockets
        shell = _sphere(m, (hp.eye_x, hp.eye_y, hp.eye_z), hp.eye_radius + hp.lid_gap)
        d = _smin(d, shell, 0.0025)
        d = _smin(d, _capsule_z(p, (0, 0.016, 0), -0.24, -0.075, 0.05), 0.02)             # neck
        return d

    def cast(self, directions, t_max=0.32, steps=240):
        """Outermost surface point along each ray from the centre; (R, 3)."""
        dirs = np.asarray(directions, float)
        ts = np.linspace(0.0, t_max, steps)
        out = np.empty(len(dirs))
        for s in range(0, len(dirs), 4096):
            dd = dirs[s:s + 4096]
            pts = self.centre + ts[None, :, None] * dd[:, None, :]
            f = self.sdf(pts.reshape(-1, 3)).reshape(len(dd), steps)
            inside = f < 0
            last = steps - 1 - np.argmax(inside[:, ::-1], axis=1)    # last inside sample
            lo, hi = ts[last], ts[np.minimum(last + 1, steps - 1)]
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                fm = self.sdf(self.centre + mid[:, None] * dd)
                lo = np.where(fm < 0, mid, lo)
                hi = np.where(fm < 0, hi, mid)
            out[s:s + 4096] = 0.5 * (lo + hi)
        return self.centre + out[:, None] * dirs

    def seen_from_front(self, x: float, z: float, y_far: float = -0.2) -> np.ndarray:
        """The frontmost surface point at (x, z): where a ray along +Y from ``y_far`` first meets it."""
        ts = np.linspace(y_far, self.centre[1], 800)
        f = self.sdf(np.stack([np.full_like(ts, x), ts, np.full_like(ts, z)], axis=1))
        i = int(np.argmax(f < 0))
        if not f[i] < 0:
            raise ValueError(f"no surface in front at x={x}, z={z}")
        lo, hi = ts[max(i - 1, 0)], ts[i]
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if self.sdf(np.array([[x, mid, z]]))[0] < 0:
                hi = mid
            else:
                lo = mid
        return np.array([x, 0.5 * (lo + hi), z])

    def normal(self, p, h=1e-5):
        g = np.stack([(self.sdf(p + e) - self.sdf(p - e)) / (2 * h) for e in np.eye(3) * h], axis=-1)
        return g / np.linalg.norm(g, axis=-1, keepdims=True)

    # The eye openings: an almond on the lid shell around each eye.
    def margin_heights(self, t):
        """Heights (upper, lower) of the eye-opening margins above the eye centre, metres, at
        t = x / fissure_half in [−1, 1] (t > 0 toward the outer corner)."""
        hp = self.hp
        t = np.clip(np.asarray(t, dtype=np.float64), -1.0, 1.0)
        tilt = 0.0009 * t                     # the outer corner a little higher than the inner one
        up = hp.fissure_up * (1 - t * t) ** 0.75 * (1 - 0.12 * t) + tilt
        lo = -hp.fissure_down * (1 - t * t) ** 0.9 + tilt
        return up, lo

    def margin_points(self, side, t, which):
        """3D points (…, 3) of the upper (``which="up"``) or lower margin on the lid shell."""
        hp = self.hp
        c = self.eye_c[0 if side == "L" else 1]
        sx = 1.0 if side == "L" else -1.0
        up, lo = self.margin_heights(t)
        zz = up if which == "up" else lo
        x = np.asarray(t, dtype=np.float64) * hp.fissure_half
        r = hp.eye_radius + hp.lid_gap
        yy = -np.sqrt(np.maximum(r * r - x * x - zz * zz, 0.0))
        return c + np.stack([sx * x, yy, zz], axis=-1)

    def eye_coords(self, p, side):
        """(t, h): across-position t = x / fissure_half and height h (metres) relative to an eye."""
        c = self.eye_c[0 if side == "L" else 1]
        q = np.asarray(p, dtype=np.float64) - c
        sx = 1.0 if side == "L" else -1.0
        return q[..., 0] * sx / self.hp.fissure_half, q[..., 2]


def _density_grid(n, lo, hi, centre, width, extra):
    """n values on [lo, hi], denser (by 1 + extra) within ~width of centre."""
    fine = np.linspace(lo, hi, 20001)
    dens = 1.0 + extra * np.exp(-0.5 * ((fine - centre) / width) ** 2)
    cdf = np.concatenate([[0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(fine))])
    return np.interp(np.linspace(0, cdf[-1], n), cdf, fine)


def _dir_angles(points, centre):
    """Polar angle θ (from +Z) and azimuth φ (from −Y toward +X) of points seen from centre."""
    d = np.asarray(points, dtype=np.float64) - centre
    r = np.linalg.norm(d, axis=-1)
    return np.arccos(np.clip(d[..., 2] / r, -1.0, 1.0)), np.arctan2(d[..., 0], -d[..., 1])


def _latlong(shape: _Shape, hp: HeadParams):
    """The quad mesh: a θ/φ grid, warped so that rows run exactly along the lip contact line and
    along both margins of each eye opening; returns (V, faces, info)."""
    nr, nc = hp.n_down, hp.n_around
    phis = _density_grid(nc + 1, -math.pi, math.pi, 0.0, 0.75, hp.face_density)[:-1]
    thetas = _density_grid(nr, 0.04, math.pi - 0.16, 1.72, 0.5, hp.face_density)
    th_m, _ = _dir_angles(np.array([0.0, -0.086, hp.mouth_z]), shape.centre)
    jm = int(np.argmin(np.abs(thetas - th_m)))
    thetas[jm] = th_m
    TH = np.repeat(thetas[:, None], nc, axis=1)
    PH = np.repeat(phis[None, :], nr, axis=0)
    vid = np.arange(nr * nc).reshape(nr, nc)
    canon = np.arange(nr * nc)                  # vertex merges at the eye corners
    skip = set()                                # faces (j, i) inside the eye openings
    eyes = {}
    band, fan = 5, 4
    for side in ("L", "R"):
        t = np.linspace(-1.0, 1.0, 801)
        th_u, ph_u = _dir_angles(shape.margin_points(side, t, "up"), shape.centre)
        th_l, ph_l = _dir_angles(shape.margin_points(side, t, "lo"), shape.centre)
        ou, ol = np.argsort(ph_u), np.argsort(ph_l)
        lo_end, hi_end = (0, -1) if ph_u[0] < ph_u[-1] else (-1, 0)
        ph_lo, ph_hi = ph_u[lo_end], ph_u[hi_end]
        cols = np.flatnonzero((phis > ph_lo) & (phis < ph_hi))
        c_lo, c_hi = int(cols.min()) - 1, int(cols.max()) + 1
        mid = int(cols[len(cols) // 2])
        j_u = int(np.argmin(np.abs(thetas - np.interp(phis[mid], ph_u[ou], th_u[ou]))))
        j_l = max(int(np.argmin(np.abs(thetas - np.interp(phis[mid], ph_l[ol], th_l[ol])))), j_u + 2)
        rows = np.arange(j_u - band, j_l + band + 1)
        for i in range(c_lo - fan, c_hi + fan + 1):
            if c_lo < i < c_hi:
                tu, tl = np.interp(phis[i], ph_u[ou], th_u[ou]), np.interp(phis[i], ph_l[ol], th_l[ol])
            else:
                end = lo_end if i <= c_lo else hi_end
                k = (c_lo - i) if i <= c_lo else (i - c_hi)        # 0 at the corner column
                s_ = k / (fan + 1.0)
                tu = th_u[end] + (thetas[j_u] - th_u[end]) * s_
                tl = th_u[end] + (thetas[j_l] - th_u[end]) * s_
                if k == 0:
                    w = np.interp(rows, [j_u - band, j_u, j_l, j_l + band], [0, 1, 1, 0])
                    PH[rows, i] = phis[i] + (ph_u[end] - phis[i]) * w
            TH[rows, i] = np.interp(rows, [j_u - band, j_u, j_l, j_l + band],
                                    [thetas[j_u - band], tu, tl, thetas[j_l + band]])
        for c in (c_lo, c_hi):
            canon[vid[j_u:j_l + 1, c]] = vid[j_u, c]
        skip.update((j, i) for j in range(j_u, j_l) for i in range(c_lo, c_hi))
        eyes[side] = {"upper": [int(vid[j_u, i]) for i in range(c_lo, c_hi + 1)],
                      "lower": [int(vid[j_l, i]) for i in range(c_lo, c_hi + 1)],
                      "corners": (int(vid[j_u, c_lo]), int(vid[j_u, c_hi]))}
    # The mouth row: in each column near the mouth, the ray that finds the crease between the lips
    # (the nearest surface point around the contact height), with the rows around it following.
    front_cols = np.flatnonzero(np.abs(phis) < 0.45)
    probe = th_m + np.linspace(-0.035, 0.035, 57)
    PR, PC = np.meshgrid(probe, phis[front_cols], indexing="ij")
    pdirs = np.stack([np.sin(PR) * np.sin(PC), -np.sin(PR) * np.cos(PC), np.cos(PR)], axis=-1)
    hits = shape.cast(pdirs.reshape(-1, 3)).reshape(len(probe), len(front_cols), 3)
    dist = np.linalg.norm(hits - shape.centre, axis=-1)
    crease = probe[np.argmin(dist, axis=0)]
    mouth_cols = front_cols[np.abs(hits[0, :, 0]) < 1.3 * hp.mouth_half]
    crease = dict(zip(front_cols.tolist(), crease.tolist()))
    mrows = np.arange(jm - band, jm + band + 1)
    for i in mouth_cols:
        w = np.interp(abs(hits[0, list(front_cols).index(i), 0]), [hp.mouth_half, 1.3 * hp.mouth_half], [1.0, 0.0])
        target = thetas[jm] + w * (crease[int(i)] - thetas[jm])
        TH[mrows, i] = np.interp(mrows, [jm - band, jm, jm + band], [thetas[jm - band], target, thetas[jm + band]])
    dirs = np.stack([np.sin(TH) * np.sin(PH), -np.sin(TH) * np.cos(PH), np.cos(TH)], axis=-1)
    pts = shape.cast(dirs.reshape(-1, 3)).reshape(nr, nc, 3)
    V = pts.reshape(-1, 3)
    # The mouth slit: row jm between the corners is split. Faces above it (the upper lip) keep the
    # row's vertices, faces below it (the lower lip) get duplicates; the corners stay shared.
    xs, front = pts[jm, :, 0], pts[jm, :, 1] < shape.centre[1]
    inner = np.flatnonzero(front & (np.abs(xs) < hp.mouth_half))
    if inner.size < 3:
        raise ValueError("the mouth slit has fewer than 3 vertices: raise n_around")
    dup = {int(vid[jm, i]): len(V) + k for k, i in enumerate(inner)}
    V = np.concatenate([V, V[[vid[jm, i] for i in inner]]])
    faces = []
    for j in range(nr - 1):
        for i in range(nc):
            if (j, i) in skip:
                continue
            i2 = (i + 1) % nc
            f = [int(canon[v]) for v in (vid[j, i], vid[j + 1, i], vid[j + 1, i2], vid[j, i2])]
            if j == jm:
                f = [dup.get(v, v) for v in f]
            f = [v for k, v in enumerate(f) if v != f[k - 1]]       # merged corner: quad → triangle
            if len(set(f)) >= 3:
                faces.append(tuple(f))
    # Caps: a fan at the crown, a fan at the bottom of the neck.
    top, bottom = len(V), len(V) + 1
    V = np.concatenate([V, shape.cast(np.array([[0, 0, 1.0]])), pts[-1].mean(axis=0)[None]])
    for i in range(nc):
        faces.append((top, int(vid[0, i]), int(vid[0, (i + 1) % nc])))
        faces.append((bottom, int(vid[-1, (i + 1) % nc]), int(vid[-1, i])))
    ends = [int(inner.min()) - 1, int(inner.max()) + 1]
    info = {"upper_lip_edge": [int(vid[jm, i]) for i in inner],
            "lower_lip_edge": [dup[int(vid[jm, i])] for i in inner],
            "mouth_corners": [int(vid[jm, e % nc]) for e in ends], "eyes": eyes}
    return V, faces, info


def _icosphere(level):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
         (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(x, float) / np.linalg.norm(x) for x in v]
    for _ in range(level):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        nf = []
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return np.array(verts), f


def _ico(shape: _Shape, hp: HeadParams):
    dirs, faces = _icosphere(hp.ico_level)
    # Rotate so that a vertex does not sit exactly on the nose axis; keep the face front dense enough.
    V = shape.cast(dirs)
    return V, [tuple(int(i) for i in f) for f in faces], None


# --- eyes, mouth interior -----------------------------------------------------------------------

def _ellipsoid_mesh(c, r, n_u=32, n_v=16):
    """A closed UV ellipsoid; (V, faces)."""
    th = np.linspace(0, math.pi, n_v + 1)[1:-1]
    ph = np.linspace(0, 2 * math.pi, n_u, endpoint=False)
    TH, PH = np.meshgrid(th, ph, indexing="ij")
    V = np.stack([np.sin(TH) * np.cos(PH), np.sin(TH) * np.sin(PH), np.cos(TH)], -1).reshape(-1, 3)
    V = np.concatenate([V, [[0, 0, 1], [0, 0, -1]]]) * np.asarray(r) + np.asarray(c)
    faces = []
    idx = np.arange((n_v - 1) * n_u).reshape(n_v - 1, n_u)
    for j in range(n_v - 2):
        for i in range(n_u):
            faces.append((idx[j, i], idx[j, (i + 1) % n_u], idx[j + 1, (i + 1) % n_u], idx[j + 1, i]))
    top, bot = len(V) - 2, len(V) - 1
    for i in range(n_u):
        faces.append((top, idx[0, (i + 1) % n_u], idx[0, i]))
        faces.append((bot, idx[-1, i], idx[-1, (i + 1) % n_u]))
    return V, faces


def _mouth_parts(hp: HeadParams):
    """Mouth cavity and teeth arches behind the lips; (V, faces, colours, kind) with kind 0 cavity,
    1 upper teeth, 2 lower teeth."""
    parts = []
    z = hp.mouth_z
    cv, cf = _ellipsoid_mesh((0, -0.056, z - 0.002), (hp.mouth_half + 0.004, 0.02, 0.017), 28, 14)
    parts.append((cv, cf, (0.32, 0.08, 0.08), 0))
    for kind, dz in ((1, 0.0042), (2, -0.0042)):
        # A curved band of teeth: an arc of boxes following the dental arch.
        V, F = [], []
        n = 10
        for k in range(n):
            a0 = -0.95 + 1.9 * k / n + 0.02
            a1 = -0.95 + 1.9 * (k + 1) / n - 0.02
            ring = []
            for a in (a0, a1):
                for depth in (0.0, 0.004):
                    rx, ry = hp.mouth_half * 0.78 - depth * 0.3, 0.013 - depth
                    x, y = rx * math.sin(a), -0.066 - ry * math.cos(a) + 0.0
                    for h in (-0.0036, 0.0036):
                        ring.append((x, y, z + dz + h * (1.0 if kind == 1 else 1.0)))
            base = len(V)
            V.extend(ring)
            # ring order: (a0,d0,h-),(a0,d0,h+),(a0,d1,h-),(a0,d1,h+),(a1,d0,h-),(a1,d0,h+),(a1,d1,h-),(a1,d1,h+)
            b = base
            F += [(b + 0, b + 4, b + 5, b + 1), (b + 2, b + 3, b + 7, b + 6), (b + 0, b + 1, b + 3, b + 2),
                  (b + 4, b + 6, b + 7, b + 5), (b + 1, b + 5, b + 7, b + 3), (b + 0, b + 2, b + 6, b + 4)]
        parts.append((np.array(V), F, (0.86, 0.84, 0.78), kind))
    return parts


# --- colour -------------------------------------------------------------------------------------

def _noise(V, rng, n, lo, hi):
    """A sum of n random plane waves with wave numbers in [lo, hi] rad/m; roughly in [−1, 1]."""
    out = np.zeros(len(V))
    for _ in range(n):
        k = rng.normal(0, 1, 3)
        k *= rng.uniform(lo, hi) / np.linalg.norm(k)
        out += np.sin(V @ k + rng.uniform(0, 2 * math.pi))
    return out / math.sqrt(n / 2)


def _colours(shape: _Shape, hp: HeadParams, V):
    rng = np.random.default_rng(hp.seed)
    x, y, z = V[:, 0], V[:, 1], V[:, 2]
    col = np.tile(_srgb_to_linear(hp.skin), (len(V), 1))
    col *= (1.0 + 0.05 * _noise(V, rng, 8, 40, 300))[:, None]
    # Freckles, centred on the skin of the face's front: the texture a tracker follows on real skin
    # (spots placed in the volume would mostly miss the surface).
    face = np.flatnonzero((y < -0.03) & (np.abs(x) < 0.075) & (z > -0.11) & (z < 0.09))
    spots = np.zeros(len(V))
    for c, a in zip(V[rng.choice(face, 1200, replace=False)], rng.uniform(0.5, 1.0, 1200)):
        d2 = np.sum((V - c) ** 2, axis=1)
        near = d2 < (4 * 0.0014) ** 2
        spots[near] += a * np.exp(-d2[near] / (2 * 0.0014 ** 2))
    col *= (1.0 - 0.3 * np.clip(spots, 0, 1))[:, None]

    def paint(weight, rgb):
        nonlocal col
        w = np.clip(weight, 0, 1)[:, None]
        col = col * (1 - w) + _srgb_to_linear(rgb) * w

    front = y < -0.03
    for sx in (1, -1):                                    # rosy cheeks
        d = np.linalg.norm(V - (sx * 0.042, -0.072, -0.022), axis=1)
        paint(0.3 * np.exp(-(d / 0.02) ** 2), (0.86, 0.48, 0.44))
    # Lips: vermilion between the outer contour curves, a darker line at the slit.
    zm = hp.mouth_z
    t = np.clip(x / hp.mouth_half, -1, 1)
    bow = 0.0011 * np.exp(-((np.abs(t) - 0.3) / 0.17) ** 2) - 0.0007 * np.exp(-(t / 0.13) ** 2)
    top = zm + hp.upper_lip * (1 - t ** 2) ** 0.6 + bow
    bottom = zm - hp.lower_lip * (1 - t ** 2) ** 0.7
    inlip = front & (np.abs(x) < hp.mouth_half) & (y < -0.06)
    soft = np.clip(np.minimum(top - z, z - bottom) / 0.0014 + 0.5, 0, 1) * inlip
    paint(soft, hp.lips)
    paint(front * np.exp(-((z - zm) / 0.0007) ** 2) * (np.abs(x) < hp.mouth_half), (0.22, 0.07, 0.07))
    # Brows: an arc above each eye, with hair strands.
    strands = 0.7 + 0.3 * np.clip(_noise(V, rng, 6, 1500, 3000), -1, 1)
    for sx in (1, -1):
        bx = (sx * x - 0.010) / 0.045
        arch, thick = _brow_arch(hp, bx)
        inside = front & (bx > -0.05) & (bx < 1.02)
        edge = np.clip((thick - np.abs(z - arch)) / 0.0015, 0, 1)
        ends = np.clip(np.minimum(bx + 0.05, 1.02 - bx) / 0.1, 0, 1)
        paint(inside * edge * ends * strands, (0.19, 0.12, 0.08))
    # Lashes along the upper margins, a fine line at the lower ones, the lid crease.
    for side in ("L", "R"):
        c = shape.eye_c[0 if side == "L" else 1]
        tt, hh = shape.eye_coords(V, side)
        up, lo = shape.margin_heights(tt)
        near = (np.abs(tt) < 1.08) & (V[:, 1] < c[1]) & (np.linalg.norm(V - c, axis=1) < 0.03)
        paint(near * np.exp(-((hh - up) / 0.0008) ** 2) * (hh >= up - 0.0005), (0.06, 0.04, 0.03))
        paint(0.7 * near * np.exp(-((hh - lo) / 0.0005) ** 2), (0.33, 0.2, 0.17))
        paint(0.3 * near * np.exp(-((hh - up - 0.0045) / 0.0009) ** 2) * (np.abs(tt) < 0.95), (0.52, 0.34, 0.28))
    # Nostrils: on the underside of the nose.
    tip = np.asarray(hp.nose_tip)
    for sx in (1, -1):
        d = np.linalg.norm((V - (sx * 0.0072, tip[1] + 0.010, tip[2] - 0.0095)) / (0.0035, 0.0045, 0.002), axis=1)
        paint(1.3 * np.exp(-d ** 2 * 1.5), (0.18, 0.07, 0.06))
    # Hair: the top and back of the head, with a hairline on the forehead.
    hairline = 0.084 - 0.014 * (np.abs(x) / 0.07) ** 2
    hair = ((z > hairline) | ((y > 0.015) & (z > -0.035 - 0.3 * np.abs(x)))
            | ((np.abs(x) > 0.064) & (z > 0.02 + 0.4 * (y + 0.02)) & (y > -0.05)))
    soft_hair = np.clip((z - hairline) / 0.004 + 0.5, 0, 1) * (y < 0.015) + hair * (y >= 0.015)
    hair_w = np.maximum(hair * 1.0, soft_hair) * (0.85 + 0.15 * np.clip(_noise(V, rng, 6, 800, 2500), -1, 1))
    paint(hair_w, hp.hair)
    return np.concatenate([np.clip(col, 0, 1), np.ones((len(V), 1))], axis=1).astype(np.float32)


def _brow_arch(hp: HeadParams, bx):
    """Height and half-thickness of the brow at bx (0 inner end … 1 outer end)."""
    bx = np.asarray(bx, dtype=np.float64)
    b = np.clip(bx, 0, 1)
    arch = hp.eye_z + 0.0150 + 0.0050 * np.sin(b * math.pi * 0.9) - 0.003 * np.clip(bx - 0.75, 0, 1)
    thick = 0.0043 * (1.1 - 0.55 * b)
    return arch, thick


# --- landmarks ----------------------------------------------------------------------------------

def _landmarks(shape: _Shape, hp: HeadParams, V, info):
    def on_surface(target):
        d = np.asarray(target, dtype=np.float64) - shape.centre
        return shape.cast(d[None] / np.linalg.norm(d))[0]

    lm = {"EYE_L": shape.eye_c[0].copy(), "EYE_R": shape.eye_c[1].copy()}
    for side, (up_id, lo_id, corner_id) in (("L", ("P5", "P7", "P9")), ("R", ("P6", "P8", "P10"))):
        lm[up_id] = on_surface(shape.margin_points(side, 0.0, "up"))
        lm[lo_id] = on_surface(shape.margin_points(side, 0.0, "lo"))
        lm[corner_id] = on_surface(shape.margin_points(side, 1.0, "up"))
    zm = hp.mouth_z
    bow_mid = -0.0007 + 0.0011 * math.exp(-(0.3 / 0.17) ** 2)
    lm["P1"] = on_surface((0.0, -0.09, zm + hp.upper_lip + bow_mid))
    lm["P2"] = on_surface((0.0, -0.09, zm - hp.lower_lip))
    if info is not None:
        a, b = (V[i] for i in info["mouth_corners"])
        lm["P3"], lm["P4"] = (a, b) if a[0] > b[0] else (b, a)
    else:
        lm["P3"] = on_surface((hp.mouth_half, -0.08, zm))
        lm["P4"] = on_surface((-hp.mouth_half, -0.08, zm))
    for sx, mid_id, outer_id in ((1, "P11", "P13"), (-1, "P12", "P14")):
        for pid, bx in ((mid_id, 0.45), (outer_id, 0.97)):
            # On the painted brow as the front view shows it (the paint is laid by x and z): a ray from
            # the centre, as for the other points, met the temple's skin 0.12 eye distances below the
            # brow's outer end and medial to it, where the skin curves back.
            arch, _ = _brow_arch(hp, bx)
            lm[pid] = shape.seen_from_front(sx * (0.010 + 0.045 * bx), float(arch))
    lm["N"] = on_surface(np.asarray(hp.nose_tip) + (0, -0.01, 0))
    lm["JAW"] = np.array([0.0, 0.002, -0.018])
    return lm


def _cut_openings(shape: _Shape, V, faces):
    """For meshes not built around the eyes (``"ico"``): drop faces whose centre is in an opening."""
    F = np.array([np.mean(V[list(f)], axis=0) for f in faces])
    drop = np.zeros(len(faces), bool)
    for side in ("L", "R"):
        c = shape.eye_c[0 if side == "L" else 1]
        tt, hh = shape.eye_coords(F, side)
        up, lo = shape.margin_heights(tt)
        drop |= (np.abs(tt) < 1) & (hh < up) & (hh > lo) & (F[:, 1] < c[1]) & (np.linalg.norm(F - c, axis=1) < 0.02)
    return [f for f, d in zip(faces, drop) if not d]


def make_head(params: HeadParams = HeadParams()) -> HeadMesh:
    """Build the sample head (see the module docstring)."""
    hp = params
    if hp.topology not in ("latlong", "ico"):
        raise ValueError(f"topology must be 'latlong' or 'ico', got {hp.topology!r}")
    shape = _Shape(hp)
    if hp.topology == "latlong":
        V, faces, info = _latlong(shape, hp)
    else:
        V, faces, info = _ico(shape, hp)
        faces = _cut_openings(shape, V, faces)
    # Drop vertices no face uses (inside the eye openings, merged corners).
    used = np.zeros(len(V), bool)
    for f in faces:
        used[list(f)] = True
    remap = -np.ones(len(V), np.int64)
    remap[used] = np.arange(int(used.sum()))
    V = V[used]
    faces = [tuple(int(remap[i]) for i in f) for f in faces]
    groups = {}
    if info is not None:
        info["mouth_corners"] = [int(remap[i]) for i in info["mouth_corners"]]
        groups["upper_lip_edge"] = remap[info["upper_lip_edge"]]
        groups["lower_lip_edge"] = remap[info["lower_lip_edge"]]
        for side, e in info["eyes"].items():
            groups[f"lid_margin_upper_{side}"] = remap[e["upper"]]
            groups[f"lid_margin_lower_{side}"] = remap[e["lower"]]
    lm = _landmarks(shape, hp, V, info)
    colors = _colours(shape, hp, V)
    # Mouth interior and teeth, excluded from the muscles.
    exclude = []
    for pv, pf, rgb, kind in _mouth_parts(hp):
        base = len(V)
        V = np.concatenate([V, pv])
        faces += [tuple(int(i) + base for i in f) for f in pf]
        c = np.concatenate([_srgb_to_linear(rgb), [1.0]]).astype(np.float32)
        colors = np.concatenate([colors, np.tile(c, (len(pv), 1))])
        exclude.extend(range(base, base + len(pv)))
    groups["exclude"] = np.array(exclude, dtype=np.int64)
    notes = [] if info is not None else ["the lips are fused (one surface): the mouth opens by stretching them"]
    return HeadMesh(vertices=V, faces=faces, colors=colors, landmarks=lm, groups=groups, notes=notes)


def make_eyeballs(params: HeadParams = HeadParams()) -> HeadMesh:
    """The two eyeballs (sclera, iris, pupil by vertex colour) as one mesh; landmarks are empty."""
    hp = params
    V_all, F_all, C_all = [], [], []
    for sx in (1, -1):
        c = np.array([sx * hp.eye_x, hp.eye_y, hp.eye_z])
        v, f = _ellipsoid_mesh((0, 0, 0), (hp.eye_radius,) * 3, 40, 24)
        # Poles of _ellipsoid_mesh are on ±Z; turn them to look along −Y.
        v = v[:, [0, 2, 1]] * (1, -1, 1)
        f = [tuple(reversed(ff)) for ff in f]
        ang = np.degrees(np.arccos(np.clip(-v[:, 1] / hp.eye_radius, -1, 1)))
        col = np.where((ang < 7.0)[:, None], _srgb_to_linear((0.03, 0.03, 0.03)),
                       np.where((ang < 17.5)[:, None], _srgb_to_linear(hp.iris) * (0.8 + 0.2 * np.cos(np.arctan2(v[:, 2], v[:, 0]) * 12))[:, None],
                                _srgb_to_linear((0.92, 0.9, 0.87))))
        base = sum(len(x) for x in V_all)
        V_all.append(v + c)
        F_all += [tuple(int(i) + base for i in ff) for ff in f]
        C_all.append(col)
    col = np.concatenate(C_all)
    rgba = np.concatenate([col, np.ones((len(col), 1))], axis=1).astype(np.float32)
    return HeadMesh(vertices=np.concatenate(V_all), faces=F_all, colors=rgba, landmarks={})


# --- the shipped copy --------------------------------------------------------------------------

SHIPPED = Path(__file__).with_name("sample_head.npz")
"""The default sample head as built by this module, shipped so that Add ▸ Mesh ▸ FaceDrive Sample Head
does not build it (seconds) in front of the user; ``scripts/make_sample_head_data.py`` writes it."""


def source_digest() -> str:
    """SHA-1 of this module's source: the shipped head is used only if this very code made it."""
    return hashlib.sha1(Path(__file__).read_bytes()).hexdigest()


def save_head(head: HeadMesh, path) -> None:
    """Write a head (and the digest of the code that made it) as a compressed .npz, no pickles."""
    sizes = np.fromiter((len(f) for f in head.faces), dtype=np.int32, count=len(head.faces))
    loops = np.fromiter((i for f in head.faces for i in f), dtype=np.int32, count=int(sizes.sum()))
    ids = sorted(head.landmarks)
    arrays = {"digest": np.array(source_digest()), "vertices": np.asarray(head.vertices, np.float64),
              "sizes": sizes, "loops": loops, "colors": np.asarray(head.colors, np.float32),
              "landmark_ids": np.array(ids), "landmarks": np.array([head.landmarks[k] for k in ids], np.float64),
              "notes": np.array(list(head.notes), dtype=str)}
    for name, idx in head.groups.items():
        arrays[f"group:{name}"] = np.asarray(idx, np.int64)
    np.savez_compressed(path, **arrays)


def load_head(path) -> HeadMesh:
    with np.load(path, allow_pickle=False) as d:
        sizes, loops = d["sizes"], d["loops"]
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        faces = [tuple(int(i) for i in loops[s:s + n]) for s, n in zip(starts, sizes)]
        groups = {k.split(":", 1)[1]: d[k] for k in d.files if k.startswith("group:")}
        landmarks = {str(k): v.copy() for k, v in zip(d["landmark_ids"], d["landmarks"])}
        return HeadMesh(d["vertices"].copy(), faces, d["colors"].copy(), landmarks, groups,
                        [str(n) for n in d["notes"]])


def sample_head(params: HeadParams = HeadParams()) -> HeadMesh:
    """The sample head: the shipped copy where it was made by this code with these parameters, else built."""
    if params == HeadParams() and SHIPPED.exists():
        try:
            with np.load(SHIPPED, allow_pickle=False) as d:
                fresh = str(d["digest"]) == source_digest()
            if fresh:
                return load_head(SHIPPED)
        except (OSError, ValueError, KeyError):
            pass
    return make_head(params)
