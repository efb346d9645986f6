"""Analytic reference solutions (SPEC "Analytic anchors"), linear-elastic limits; mm, N, MPa.

- Hertz, rigid flat on an elastic sphere (or rigid sphere on a half-space), no adhesion:
      F = (4/3) E* R^(1/2) d^(3/2),   a = sqrt(R d)                          (a << R)
  and the indentation at a force F, d = (3 F / (4 E* R^(1/2)))^(2/3)
- JKR: pull-off (fixed load and fixed grips alike) F = (3/2) pi w R; zero-load contact radius
      a0^3 = 9 pi w R^2 / (2 E*)
- DMT: F = 2 pi w R
- Maugis parameter lambda = 2 sigma (R / (pi w K^2))^(1/3), K = 4 E* / 3 (JKR when lambda > ~5,
  DMT when < ~0.1), and the Maugis-Dugdale pull-off between them by the fit of Pietrement and
  Troyon (J. Colloid Interface Sci. 226 (2000) 166), within about 1% of Maugis's solution:
      F / (pi w R) = 7/4 - (1/4) (4.04 lambda^(1/4) - 1) / (4.04 lambda^(1/4) + 1)
- Kendall, rigid flat punch of radius a on a half-space: F = sqrt(8 pi E* w a^3)
  (cohesive zone << a)
- strength limit of a flat punch: F = sigma pi a^2 (cohesive zone >> a)
- between the two, the rigid flat punch on a linear half-space with the bilinear law, F / F_Kendall
  against a / l (SPEC: axisymmetric ring-collocation boundary elements, converged to 0.02%),
  tabulated in :data:`BILINEAR_FLAT_PUNCH`, and the Dugdale (constant-traction) closed form
  :func:`dugdale_flat_punch_ratio`: bonded core radius c, m = a / c,
      F = 2 sigma (c sqrt(a^2 - c^2) + a^2 arccos(c / a)),
      (4 sigma c / (pi E*)) (sqrt(m^2 - 1) arccos(1 / m) - m + 1) = w / sigma at pull-off
- Cattaneo-Mindlin partial slip: a rigid sphere pressed by P onto a half-space of shear modulus G
  and Poisson's ratio nu (contact radius a), friction mu, then loaded sideways by Q < mu P; for
  nu = 1/2 the normal and tangential problems uncouple exactly. The central stick zone has the
  radius c = a (1 - Q / (mu P))^(1/3), the tangential displacement of distant points is
      delta = 3 mu P (2 - nu) / (16 G a) [1 - (1 - Q / (mu P))^(2/3)]
  (Johnson, Contact Mechanics, 1985, eqs. 7.39 and 7.42), so at small Q the contact's tangential
  stiffness is Mindlin's 8 G a / (2 - nu)
- Coulomb's partial slip without Mindlin's simplification: Mindlin's tractions are parallel to Q,
  which is exact for nu = 0 only; for nu > 0 they make the slip in the annulus turn off the
  x axis (Cerruti's u_y = Q nu x y / (2 pi G rho^3)), against Coulomb's law (traction opposite
  to the slip increment). :func:`coulomb_partial_slip` solves the tangential problem exactly
  (the Hertz pressure given, normal and tangential uncoupled as for nu = 1/2) on the half-space:
  uniform tractions q on an n x n grid of square cells over the contact (FFT convolution with
  Cerruti's surface displacements integrated over a cell, in closed form), and per step of the
  rigid displacement delta the incremental problem
      min_q  1/2 q . K q - q . (delta e_x + s_prev)   subject to |q| <= mu p in every cell
  (s_prev the slip of earlier steps; its optimality conditions are stick, K q - s_prev = delta e_x
  where |q| < mu p, and a slip increment opposite to q where |q| = mu p), by accelerated
  projected gradients. For nu = 0 it reproduces Mindlin (to first order in the cell size:
  c / a +0.2..+0.7% at n = 64, +0.07..+0.47% at n = 128, the displacement to 0.006%); for
  nu = 1/2 its stick area is Mindlin's to 0.1% up to Q = 0.75 mu P and 1% below it at 0.9 mu P
  (n = 128, less the grid's error at nu = 0), tabulated in :data:`COULOMB_STICK_RADIUS`
- Savkoor and Briggs (Proc. R. Soc. Lond. A 356, 1977, 103), the adhesive (JKR) sphere loaded
  sideways while its contact is bonded: the tangential load T adds the mode-II energy release
  rate of the bonded circle, G_II = T^2 (2 - nu) / (32 pi G a^3) (the stored energy of Mindlin's
  bonded compliance (2 - nu) / (8 G a)), to JKR's mode-I G_I = (P1 - P)^2 / (8 pi E* a^3), and
  the edge is at the fracture criterion G_I + G_II = w with a toughness that does not depend on
  the mode mix. With P1 = K a^3 / R (K = 4 E* / 3, the Hertz load of the radius a), under the
  normal load P (compressive positive):
      (P1 - P)^2 = 6 pi w R P1 - c T^2,   c = E* (2 - nu) / (4 G)   (1.5 for nu = 1/2)
  so the contact shrinks as T grows, P1 = P + 3 pi w R + sqrt(6 pi w R P + (3 pi w R)^2 - c T^2),
  down to the critical T_c = sqrt((6 pi w R P + (3 pi w R)^2) / c), where P1 = P + 3 pi w R
  (a_c = a0 / 2^(1/3) at P = 0); past it, under a held travel, T falls along the same relation
  (T as a function of a, :func:`savkoor_briggs_shear`). For nu = 1/2 the normal and tangential
  problems uncouple and Mindlin's bonded solution is exact. With a toughness that depends on the
  mode mix, as later treatments argue from experiments (Johnson, Proc. R. Soc. A 453, 1997, 163;
  Waters and Guduru, Proc. R. Soc. A 466, 2010, 1303), the criterion becomes
  G_I + G_II = w_c(B); :func:`savkoor_briggs_mixed_shear` takes Benzeggagh and Kenane's rule of
  :mod:`ngrve.physics.cohesive`, w_c = w + (w_II - w) B^eta, in the share B = G_II / (G_I + G_II)
- the sliding block: an incompressible layer of thickness H and area A, sides periodic, pressed
  onto a rigid flat with friction mu and moved sideways by t at its far face: it sticks with
      F_t = k t,   k = A / (H / G + 1 / eps_t)
  (simple shear of the layer, exact for neo-Hookean, in series with the stick spring eps_t of
  the penalty-regularised friction, N/mm^3) until F_t = mu F_n, at t* = mu F_n / k, and slides
- Hillerborg cohesive-zone length l = E* w / sigma^2 (its home is :mod:`ngrve.lengths`;
  re-exported here as :func:`cohesive_zone_length`)

E* is the plane-strain modulus E / (1 - nu^2) (4 mu for an incompressible solid). The module is
the one home of these formulas (:mod:`ngrve.meshing` sizes the probe's contact zone with the
Hertz and JKR radii); pure Python, it imports neither Netgen nor NGSolve.
"""

from __future__ import annotations

import math

from .lengths import cohesive_zone_length

__all__ = ["cohesive_zone_length", "dmt_pull_off", "hertz_force", "hertz_indentation", "hertz_radius",
           "jkr_pull_off", "jkr_zero_load_radius", "kendall_pull_off", "maugis_dugdale_pull_off",
           "maugis_parameter", "strength_limit", "BILINEAR_FLAT_PUNCH", "dugdale_flat_punch_ratio",
           "mindlin_stick_radius", "mindlin_displacement", "coulomb_partial_slip",
           "COULOMB_STICK_RADIUS", "sliding_block_stiffness",
           "savkoor_briggs_radius", "savkoor_briggs_critical_shear", "savkoor_briggs_shear",
           "savkoor_briggs_mixed_shear", "savkoor_briggs_mixed_branch"]

# F / F_Kendall of the rigid flat punch with the bilinear law at a / l (SPEC "Analytic anchors")
BILINEAR_FLAT_PUNCH = {0.25: 0.301, 0.5: 0.410, 1.0: 0.540, 2.0: 0.675, 4.0: 0.793, 8.0: 0.880,
                       16.0: 0.935}


# c / a, the radius of the stick area of Coulomb's partial slip for nu = 1/2, at Q / (mu P), and its
# bar: coulomb_partial_slip(levels, 0.5, cells=128, steps=38) (2026-12-24, 18 min); the bar is
# the same grid's error at nu = 0 against Mindlin's exact (1 - Q / (mu P))^(1/3), +0.08 / +0.09 /
# +0.07 / +0.47% (the grid's stick area is too large there: a one-sided bar)
COULOMB_STICK_RADIUS = {0.25: (0.90940, 0.00073), 0.5: (0.79416, 0.00071), 0.75: (0.62943, 0.00044),
                        0.9: (0.46140, 0.00218)}


def hertz_force(E_star: float, R: float, d: float) -> float:
    """Hertz force (N) of indentation d (mm) of a sphere of radius R (mm)."""
    return 4.0 / 3.0 * E_star * math.sqrt(R) * d**1.5


def hertz_indentation(E_star: float, R: float, F: float) -> float:
    """Hertz indentation (mm) of a sphere of radius R (mm) under a force F (N)."""
    return (3 * F / (4 * E_star * math.sqrt(R))) ** (2 / 3)


def hertz_radius(R: float, d: float) -> float:
    """Hertz contact radius (mm)."""
    return math.sqrt(R * d)


def jkr_pull_off(w: float, R: float) -> float:
    """JKR pull-off force (N)."""
    return 1.5 * math.pi * w * R


def jkr_zero_load_radius(w: float, R: float, E_star: float) -> float:
    """JKR contact radius at zero load (mm)."""
    return (9 * math.pi * w * R**2 / (2 * E_star)) ** (1.0 / 3.0)


def dmt_pull_off(w: float, R: float) -> float:
    """DMT pull-off force (N)."""
    return 2 * math.pi * w * R


def maugis_parameter(sigma: float, R: float, w: float, E_star: float) -> float:
    """Maugis's transition parameter lambda (dimensionless)."""
    K = 4 * E_star / 3
    return 2 * sigma * (R / (math.pi * w * K**2)) ** (1.0 / 3.0)


def maugis_dugdale_pull_off(sigma: float, R: float, w: float, E_star: float) -> float:
    """Maugis-Dugdale pull-off force (N), Pietrement-Troyon fit."""
    s = 4.04 * maugis_parameter(sigma, R, w, E_star) ** 0.25
    return math.pi * w * R * (1.75 - 0.25 * (s - 1) / (s + 1))


def kendall_pull_off(E_star: float, w: float, a: float) -> float:
    """Kendall's flat-punch pull-off force (N)."""
    return math.sqrt(8 * math.pi * E_star * w * a**3)


def strength_limit(sigma: float, a: float) -> float:
    """Flat punch whose cohesive zone exceeds its radius: sigma pi a^2 (N)."""
    return sigma * math.pi * a**2


def dugdale_flat_punch_ratio(a_over_l: float) -> float:
    """F / F_Kendall of the rigid flat punch with a Dugdale (constant traction sigma) zone at
    a / l, l = E* w / sigma^2 (SPEC's closed form: the edge opening reaches w / sigma at the
    pull-off; the core radius c found by bisection on m = a / c)."""
    if a_over_l <= 0:
        raise ValueError(f"a_over_l must be > 0, got {a_over_l!r}")
    # units: a = a_over_l, l = 1, E* = 1, w = 1, sigma = 1 (the ratio is dimensionless)
    a = a_over_l

    def edge_opening(m: float) -> float:
        c = a / m
        return 4 * c / math.pi * (math.sqrt(m * m - 1) * math.acos(1 / m) - m + 1)

    lo, hi = 1.0, 2.0
    while edge_opening(hi) < 1.0:
        lo, hi = hi, 2 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if edge_opening(mid) < 1.0 else (lo, mid)
    c = a / (0.5 * (lo + hi))
    force = 2 * (c * math.sqrt(a * a - c * c) + a * a * math.acos(c / a))
    return force / math.sqrt(8 * math.pi * a**3)


def _slip_share(Q: float, mu: float, P: float) -> float:
    x = Q / (mu * P)
    if not 0 <= x <= 1:
        raise ValueError(f"Q / (mu P) must be in [0, 1] (partial slip), got {x!r}")
    return x


def mindlin_stick_radius(a: float, Q: float, mu: float, P: float) -> float:
    """Radius of the stick zone (mm) of the Cattaneo-Mindlin contact: a (1 - Q / (mu P))^(1/3)."""
    return a * (1 - _slip_share(Q, mu, P)) ** (1 / 3)


def mindlin_displacement(G: float, nu: float, a: float, Q: float, mu: float, P: float) -> float:
    """Tangential displacement (mm) of the Cattaneo-Mindlin contact under Q (N):
    3 mu P (2 - nu) / (16 G a) [1 - (1 - Q / (mu P))^(2/3)]."""
    x = _slip_share(Q, mu, P)
    return 3 * mu * P * (2 - nu) / (16 * G * a) * (1 - (1 - x) ** (2 / 3))


def _cell_integrals(x1, x2, y1, y2):
    """Integrals of 1 / rho, x^2 / rho^3, y^2 / rho^3 and x y / rho^3 over [x1, x2] x [y1, y2]
    (rho = |(x, y)|; arrays, the rectangle not containing the origin on its corners)."""
    import numpy as np

    def primitives(x, y):
        r = np.hypot(x, y)
        lx, ly = np.log(x + r), np.log(y + r)
        return x * ly + y * lx, y * lx, x * ly, -r

    corners = [(primitives(x2, y2), 1), (primitives(x1, y2), -1), (primitives(x2, y1), -1),
               (primitives(x1, y1), 1)]
    return [sum(sign * f[k] for f, sign in corners) for k in range(4)]


def coulomb_partial_slip(levels, nu: float = 0.5, cells: int = 64, steps: int = 18,
                         tolerance: float = 1e-9) -> list[dict]:
    """Coulomb's partial slip of the Hertz contact on a half-space (module docstring), at the
    loads Q / (mu P) in ``levels`` (each in (0, 1), interpolated between the ``steps`` equal
    steps of x up to 0.95 that the loading takes, delta from Mindlin's delta(x), the measured Q
    of each): per level the stick share of the contact area (c / a)^2, the area's radius c / a,
    the stick zone's half-widths along and across the load (c_x / a, c_y / a; to the outer edge of
    the last stick cell) and delta 16 G a / (3 mu P (2 - nu)); ``cells`` across the contact."""
    import numpy as np

    xs = [float(x) for x in levels]
    if not all(0 < x < 0.95 for x in xs):
        raise ValueError(f"levels: Q / (mu P) must be in (0, 0.95), got {levels!r}")
    if cells < 8 or not 0 <= nu <= 0.5:
        raise ValueError(f"cells {cells!r} must be >= 8 and nu {nu!r} in [0, 0.5]")
    n, h = cells, 2.0 / cells  # a = 1, G = 1, mu p0 = 1
    centres = (np.arange(n) + 0.5) * h - 1.0
    X, Y = np.meshgrid(centres, centres, indexing="ij")
    inside = X**2 + Y**2 < 1.0
    bound = np.where(inside, np.sqrt(np.clip(1.0 - X**2 - Y**2, 0.0, None)), 0.0)
    m = 2 * n
    offsets = np.arange(m)
    offsets = np.where(offsets < n, offsets, offsets - m) * h
    DX, DY = np.meshgrid(offsets, offsets, indexing="ij")
    i1, ixx, iyy, ixy = _cell_integrals(DX - h / 2, DX + h / 2, DY - h / 2, DY + h / 2)
    c = 1 / (2 * math.pi)
    kxx, kyy, kxy = (np.fft.rfft2(k) for k in (c * ((1 - nu) * i1 + nu * ixx),
                                                 c * ((1 - nu) * i1 + nu * iyy), c * nu * ixy))

    def displacement(q):  # u = K q at the cell centres, inside the contact
        fx, fy = np.fft.rfft2(q[0], s=(m, m)), np.fft.rfft2(q[1], s=(m, m))
        return np.array([np.fft.irfft2(kxx * fx + kxy * fy, s=(m, m))[:n, :n],
                         np.fft.irfft2(kxy * fx + kyy * fy, s=(m, m))[:n, :n]]) * inside

    def clamp(q):  # the projection onto |q| <= mu p
        r = np.hypot(q[0], q[1])
        return q * np.where(r > bound, bound / np.maximum(r, 1e-300), 1.0)

    v = np.ones((2, n, n)) * inside  # K's largest eigenvalue by power iteration
    for _ in range(40):
        w = displacement(v)
        lipschitz = 1.02 * math.sqrt((w**2).sum() / (v**2).sum())
        v = w / np.abs(w).max()
    P = 2 * math.pi / 3  # mu P of the continuous Hertz pressure; the grid's below
    q = np.zeros((2, n, n))
    slip = np.zeros((2, n, n))
    rows = [dict(x=0.0, share=1.0, cx=1.0, cy=1.0, delta=0.0)]
    for k in range(1, steps + 1):
        x = 0.95 * k / steps
        delta = mindlin_displacement(1.0, nu, 1.0, x * P, 1.0, P)
        target = slip + np.array([delta, 0.0])[:, None, None] * inside
        y, t = q.copy(), 1.0
        for _ in range(200000):
            q_new = clamp(y - (displacement(y) - target) / lipschitz)
            change = np.abs(q_new - q).max()
            t_new = (1 + math.sqrt(1 + 4 * t * t)) / 2
            y = q_new + (t - 1) / t_new * (q_new - q)
            q, t = q_new, t_new
            if change < tolerance:
                break
        increment = displacement(q) - target
        stick = inside & (np.hypot(q[0], q[1]) < bound * (1 - 1e-6))
        on_x, on_y = stick & (np.abs(Y) < h), stick & (np.abs(X) < h)
        rows.append(dict(x=q[0].sum() / bound.sum(), share=stick.sum() / inside.sum(), delta=delta,
                         cx=np.abs(X[on_x]).max() + h / 2 if on_x.any() else 0.0,
                         cy=np.abs(Y[on_y]).max() + h / 2 if on_y.any() else 0.0))
        slip += increment * ~stick
    scale = mindlin_displacement(1.0, nu, 1.0, P, 1.0, P)  # delta at gross sliding
    loads = [r["x"] for r in rows]
    out = []
    for x in xs:
        row = {key: float(np.interp(x, loads, [r[key] for r in rows])) for key in ("share", "cx", "cy", "delta")}
        out.append({"level": x, "stick_share": row["share"], "stick_radius": math.sqrt(row["share"]),
                    "stick_x": row["cx"], "stick_y": row["cy"], "displacement": row["delta"] / scale})
    return out


def sliding_block_stiffness(area: float, thickness: float, G: float, stick_stiffness: float) -> float:
    """Tangential stiffness k = A / (H / G + 1 / eps_t) (N/mm) of the sticking sliding block."""
    return area / (thickness / G + 1 / stick_stiffness)


def _sb_factor(E_star: float, G: float, nu: float) -> float:
    """c = E* (2 - nu) / (4 G) of Savkoor and Briggs's relation (module docstring)."""
    return E_star * (2 - nu) / (4 * G)


def savkoor_briggs_radius(P: float, T: float, w: float, R: float, E_star: float, G: float,
                          nu: float = 0.5) -> float:
    """Bonded contact radius a (mm) of the adhesive sphere under the normal load P and the
    tangential load T (N) below the critical one: a^3 = R P1 / K with
    P1 = P + 3 pi w R + sqrt(6 pi w R P + (3 pi w R)^2 - c T^2) (module docstring); T = 0 is
    JKR's radius at the load P."""
    j = 3 * math.pi * w * R
    disc = 2 * j * P + j * j - _sb_factor(E_star, G, nu) * T * T
    if disc < 0:
        raise ValueError(f"T = {T!r} N is past Savkoor and Briggs's critical tangential load "
                         f"{savkoor_briggs_critical_shear(P, w, R, E_star, G, nu):.6g} N")
    return hertz_radius(R, hertz_indentation(E_star, R, P + j + math.sqrt(disc)))


def savkoor_briggs_critical_shear(P: float, w: float, R: float, E_star: float, G: float,
                                  nu: float = 0.5) -> float:
    """Savkoor and Briggs's critical tangential load (N): T_c = sqrt((6 pi w R P + (3 pi w R)^2)
    / c), the largest T a bonded contact under the normal load P carries."""
    j = 3 * math.pi * w * R
    return math.sqrt((2 * j * P + j * j) / _sb_factor(E_star, G, nu))


def savkoor_briggs_shear(a: float, P: float, w: float, R: float, E_star: float, G: float,
                         nu: float = 0.5) -> float:
    """The tangential load T (N) at which the bonded contact of radius a (mm) under the normal
    load P (N) is at the fracture criterion: T^2 = (6 pi w R P1 - (P1 - P)^2) / c, P1 = K a^3 / R;
    NaN where no T >= 0 puts it there (a larger than JKR's radius at P, or below a Hertz-like
    state that the load P alone keeps open)."""
    P1 = hertz_force(E_star, R, a * a / R)  # the Hertz load of the radius a
    released = 6 * math.pi * w * R * P1
    t2 = released - (P1 - P) ** 2
    if t2 < -1e-12 * released:  # beyond round-off
        return math.nan
    return math.sqrt(max(t2, 0.0) / _sb_factor(E_star, G, nu))


def savkoor_briggs_mixed_shear(a: float, P: float, w: float, work_shear: float, eta: float,
                               R: float, E_star: float, G: float, nu: float = 0.5) -> float:
    """The tangential load T (N) at which the bonded contact of radius a (mm) under the normal
    load P (N) is at the mode-dependent criterion G_I + G_II = w + (w_II - w) B^eta,
    B = G_II / (G_I + G_II) (module docstring; w_II = ``work_shear`` >= w, N/mm): G_II is the
    root of that equation at the contact's G_I, and T = sqrt(8 pi E* a^3 G_II / c). NaN where
    G_I alone exceeds w. w_II = w is :func:`savkoor_briggs_shear`."""
    from scipy.optimize import brentq

    if work_shear < w:
        raise ValueError(f"work_shear = {work_shear!r} N/mm: must be >= w = {w!r}")
    P1 = hertz_force(E_star, R, a * a / R)  # the Hertz load of the radius a
    g_1 = (P1 - P) ** 2 / (8 * math.pi * E_star * a**3)
    if g_1 > w * (1 + 1e-12):
        return math.nan

    def excess(x: float) -> float:
        total = g_1 + x
        share = x / total if total > 0 else 1.0
        return total - w - (work_shear - w) * share**eta

    g_2 = 0.0 if excess(0.0) >= 0 else brentq(excess, 0.0, 2 * work_shear, xtol=1e-16 * work_shear,
                                              rtol=1e-13)
    return math.sqrt(8 * math.pi * E_star * a**3 * g_2 / _sb_factor(E_star, G, nu))


def savkoor_briggs_mixed_branch(P: float, w: float, work_shear: float, eta: float, R: float,
                                E_star: float, G: float, nu: float = 0.5):
    """The stable branch of :func:`savkoor_briggs_mixed_shear` under a held normal load P: its
    critical tangential load T_c (the largest T over a), the radius a_c there, and the radius
    a(T) (mm) for 0 <= T <= T_c on the branch from JKR's radius at P (T = 0) down to a_c, as
    ``(T_c, a_c, radius)``. With w_II = w these are :func:`savkoor_briggs_critical_shear` and
    :func:`savkoor_briggs_radius`."""
    from scipy.optimize import brentq, minimize_scalar

    a_jkr = savkoor_briggs_radius(P, 0.0, w, R, E_star, G, nu)

    def shear(a: float) -> float:
        t = savkoor_briggs_mixed_shear(a, P, w, work_shear, eta, R, E_star, G, nu)
        return t if math.isfinite(t) else 0.0

    grid = [a_jkr * (0.2 + 0.8 * k / 400) for k in range(401)]
    k = max(range(len(grid)), key=lambda i: shear(grid[i]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    best = minimize_scalar(lambda a: -shear(a), bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-12 * a_jkr})
    a_c, t_c = float(best.x), shear(float(best.x))

    def radius(T: float) -> float:
        if not 0 <= T <= t_c:
            raise ValueError(f"T = {T!r} N is outside [0, T_c = {t_c:.6g} N]")
        if T == 0:
            return a_jkr
        return brentq(lambda a: shear(a) - T, a_c, a_jkr, xtol=1e-14 * a_jkr)

    return t_c, a_c, radius

