"""Point windows and circle (curvature) fits; the object-frame mapping is in :mod:`tactile_cli.mapping`.

Frames and units
----------------
All quantities are SI: metres and radians. ``_o`` marks the object frame O, ``_w`` the
world frame W (see ``algorithm.md``): O has its origin at the initial contact point P1_0
and the axes of W at k = 0; afterwards it turns with the object by gamma_k. Angles are
counter-clockwise positive.

Circle representation
---------------------
Every fit returns a :class:`CircleFit` that describes the curve by a point on it
(``anchor_m``), the unit normal there (``normal``) and the signed curvature ``k`` (1/m):
the centre is ``anchor + normal / k``. A straight line is the regular value ``k = 0``
(no centre, infinite radius), so nearly flat data give ``k ~ 0`` instead of an absurd
circle. For a point ``p`` with ``w = p - anchor`` the signed orthogonal distance to the
curve is::

    g = k |w|^2 - 2 w.n,        d = g / (1 + sqrt(1 + k g))

(d > 0 on the side away from the normal; exact for circles and for the line k = 0).
The same curve written implicitly is ``A |p|^2 + B x + C y + D = 0`` with
``A = k/2, (B, C) = -(k a + n), D = k |a|^2 / 2 + a.n`` and ``B^2 + C^2 - 4 A D = 1``.

Fits (E8: algebraic Hyper fit, then geometric refinement; the fit reports its quality)
---------------------------------------------------------------------------------------
* :func:`fit_hyper`: algebraic "Hyper" fit of Al-Sharadqah & Chernov (2009), unbiased to
  second order, on centred and scaled data, solved in closed form (quartic + Newton).
* :func:`fit_geometric`: orthogonal-distance Levenberg-Marquardt refinement in
  (anchor offset, normal angle, curvature), started from the Hyper fit.
* :func:`fit_tangent`: one unknown, the signed curvature of the circle tangent to the
  fingertip at the current contact (it passes through the contact, centre on the line
  ``contact + t * normal``); Gauss-Newton on the orthogonal distances.

No fit raises for bad data: it returns a falsy :class:`CircleFit` with a ``reason``
("too few points", "non-finite points", "duplicate points", "collinear points" for data on
a line to rounding error, "did not converge", ...).
Only programming errors (unknown method, arrays of the wrong shape) raise ``ValueError``.
``ok`` means the computation succeeded; :func:`is_usable` says whether the fit's own
quality figures (curvature uncertainty, residuals against the radius) make its radius
usable -- on a few degrees of arc at realistic noise they usually do not.

References
----------
A. Al-Sharadqah, N. Chernov, "Error analysis for circle fitting algorithms",
Electron. J. Statist. 3 (2009) 886-911.
N. Chernov, C. Lesort, "Least squares fitting of circles", J. Math. Imaging Vision 23
(2005) 239-252.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "FIT_METHODS",
    "CircleFit",
    "fit_circle",
    "fit_geometric",
    "fit_hyper",
    "fit_tangent",
    "is_usable",
    "push_window",
]

FIT_METHODS = ("hyper", "geometric", "tangent")

# Points whose RMS spread about their centroid is below this fraction of their coordinate
# magnitude are "duplicate points" (their differences carry almost no significant digits).
_DUPLICATE_REL = 1e-9
# Scaled curvatures below this are rounding noise: the fit is reported as the line k = 0.
_ZERO_CURVATURE_SCALED = 1e-12
# The iterative fits stop when a step is below this fraction of the parameter's standard
# deviation (the optimisation error is then negligible against the statistical one) ...
_STAT_TOL = 0.02
# ... or below this absolute value in scaled (dimensionless) parameters (exact data).
_STEP_TOL = 1e-10
_NAN2 = np.array([math.nan, math.nan])
_NAN2.flags.writeable = False


@dataclass(frozen=True)
class CircleFit:
    """A fitted circle (or line), or a failure value.

    Attributes
    ----------
    ok : bool
        False for a failure value; ``bool(fit)`` is ``ok``.
    reason : str
        ``""`` when ok, else a short reason ("too few points", "non-finite points",
        "duplicate points", "did not converge", "non-finite contact or normal", ...).
    method : str
        ``"hyper"``, ``"geometric"`` or ``"tangent"``.
    curvature_per_m : float
        Signed curvature (1/m). Free fits: >= 0, the normal points to the centre.
        Tangent fit: positive when the centre is on the +normal side; 0 for a line.
    anchor_m : numpy.ndarray
        (2,) point on the fitted curve (m). Free fits: the curve point nearest the data
        centroid; tangent fit: the given contact point.
    normal : numpy.ndarray
        (2,) unit normal of the curve at the anchor, towards the centre when the
        curvature is positive (tangent fit: the given normal, normalised).
    rms_m : float
        RMS of the orthogonal residuals (m).
    curvature_std_per_m : float
        1-sigma uncertainty of the curvature (1/m), from the residuals and the Jacobian
        (``sigma^2 (J^T J)^-1`` with ``sigma^2 = sum d^2 / (n - p)``); ``inf`` when the
        data have no redundancy (n equal to the number of parameters).
    arc_span_rad : float
        Angle the data subtend at the fitted centre (0 for a line).
    n_points : int
        Number of points given to the fit.
    """

    ok: bool
    reason: str
    method: str
    curvature_per_m: float
    anchor_m: np.ndarray
    normal: np.ndarray
    rms_m: float
    curvature_std_per_m: float
    arc_span_rad: float
    n_points: int

    @property
    def radius_m(self) -> float:
        """Radius 1/|curvature| (m); ``math.inf`` for a line (curvature 0)."""
        k = self.curvature_per_m
        return math.inf if k == 0.0 else 1.0 / abs(k)

    @property
    def center_m(self) -> np.ndarray:
        """(2,) centre ``anchor + normal / curvature`` (m); ``[nan, nan]`` for a line."""
        k = self.curvature_per_m
        if k == 0.0:
            return np.array([math.nan, math.nan])
        return self.anchor_m + self.normal / k

    def __bool__(self) -> bool:
        return self.ok


def _failure(method: str, reason: str, n_points: int) -> CircleFit:
    return CircleFit(False, reason, method, math.nan, _NAN2, _NAN2, math.nan, math.nan,
                     math.nan, n_points)


def _reject_exact_lines(fit_function):
    """Exactly collinear points determine no circle: a failure value, not a k = 0 line.

    Noisy flat data still give ``ok`` with a curvature near 0 (their residuals are not 0);
    only data on a line to rounding error are rejected ("collinear points").
    """
    import functools

    @functools.wraps(fit_function)
    def wrapper(points_m, *args, **kwargs):
        fit = fit_function(points_m, *args, **kwargs)
        if fit.ok and fit.curvature_per_m == 0.0:
            pts = np.asarray(points_m, dtype=float)
            span = float(np.max(np.ptp(pts, axis=0))) if pts.size else 0.0
            if fit.rms_m <= 1e-9 * span:
                return _failure(fit.method, "collinear points", fit.n_points)
        return fit

    return wrapper


def _frozen2(x: float, y: float) -> np.ndarray:
    arr = np.array((x, y))
    arr.setflags(write=False)
    return arr


def _as_points(points_m) -> np.ndarray:
    """Return ``points_m`` as a float (n, 2) array; raise ValueError for other shapes."""
    pts = np.asarray(points_m, dtype=float)
    if pts.ndim == 2 and pts.shape[1] == 2:
        return pts
    if pts.size == 0:
        return pts.reshape(0, 2)
    raise ValueError(f"points must have shape (n, 2), got {pts.shape}")


# --------------------------------------------------------------------------------------
# Shared machinery of the free fits (hyper, geometric)
# --------------------------------------------------------------------------------------


_MEAN_WEIGHTS: dict[int, np.ndarray] = {}


def _mean_weights(n: int) -> np.ndarray:
    """Cached (n,) array of 1/n (a mean as one dot product)."""
    w = _MEAN_WEIGHTS.get(n)
    if w is None:
        w = np.full(n, 1.0 / n)
        w.setflags(write=False)
        if n <= 4096:
            _MEAN_WEIGHTS[n] = w
    return w


class _Prepared:
    """Centred data of one free fit.

    ``v`` holds the rows ``[1, X, Y, X^2 + Y^2]`` of the points centred on their
    centroid ``c``; ``s`` is their RMS distance to it. The fits work in the scaled
    coordinates ``x = X / s``: a quantity affine in ``(1, x, y, z)`` with coefficients
    ``(r0, r1, r2, r3)`` is one product ``[r0, r1/s, r2/s, r3/s^2] @ v``.
    """

    __slots__ = ("n", "c", "s", "v", "m")

    def __init__(self, n, c, s, v, m):
        self.n = n      # number of points
        self.c = c      # (cx, cy) centroid, m
        self.s = s      # scale, m
        self.v = v      # (4, n) central rows [1, X, Y, Z], m
        self.m = m      # scaled central moments (Mxx, Mxy, Myy, Mxz, Myz, Mzz)

    def first_point(self):
        """Direction of the first point from the centroid (not normalised)."""
        return float(self.v[1, 0]), float(self.v[2, 0])


def _prepare(points_m, method: str):
    """Check the data and centre it; a failure CircleFit for bad data."""
    pts = _as_points(points_m)
    n = pts.shape[0]
    if n < 3:
        return _failure(method, "too few points", n)
    c = _mean_weights(n).dot(pts)
    cx, cy = c.tolist()
    if not (math.isfinite(cx) and math.isfinite(cy)):
        return _failure(method, "non-finite points" if not np.isfinite(pts).all()
                        else "coordinates too large", n)
    v = np.empty((4, n))
    v[0] = 1.0
    np.subtract(pts.T, c[:, None], out=v[1:3])
    sq = v[1:3] * v[1:3]
    np.add(sq[0], sq[1], out=v[3])
    u = v[1:]
    g = u.dot(u.T).tolist()        # central sums of xx, xy, xz, yy, yz, zz
    sxx, sxy, sxz = g[0]
    syy, syz = g[1][1], g[1][2]
    szz = g[2][2]
    if not math.isfinite(szz):
        return _failure(method, "coordinates too large", n)
    s2 = (sxx + syy) / n
    s = math.sqrt(s2)
    if s == 0.0 or s <= _DUPLICATE_REL * max(abs(cx), abs(cy)):
        return _failure(method, "duplicate points", n)
    ns2 = n * s2
    ns3 = ns2 * s
    m = (sxx / ns2, sxy / ns2, syy / ns2, sxz / ns3, syz / ns3, szz / (ns2 * s2))
    return _Prepared(n, (cx, cy), s, v, m)


def _hyper_coefficients(m):
    """Solve the Hyper fit on scaled central moments; (A, B, C, D) or None if degenerate.

    Minimise ``A^T M A`` subject to ``A^T N A = 1`` with ``M`` the moment matrix of
    ``(z, x, y, 1)`` and Hyper's ``N = [[8 Mz, 0, 0, 2], [0, 1, 0, 0], [0, 0, 1, 0],
    [2, 0, 0, 0]]`` (centred data): ``M A = eta N A`` with the smallest eta >= 0.
    The fourth row gives ``D = (2 eta - Mz) A``; substituting it leaves the symmetric
    3x3 system ``K(eta) (A, B, C) = 0`` with

        K = [[Var_z - 4 Mz eta - 4 eta^2, Mxz, Myz],
             [Mxz, Mxx - eta, Mxy],
             [Myz, Mxy, Myy - eta]],

    whose determinant is the quartic
    ``(Var_z - 4 Mz eta - 4 eta^2)(eta^2 - Mz eta + Cov_xy)
    - (Mxz^2 Myy - 2 Mxz Mxy Myz + Myz^2 Mxx) + eta (Mxz^2 + Myz^2)``.
    Its smallest non-negative root is found by Newton's method from 0 (det K(0) =
    det M >= 0); the null vector of K is the largest cross product of two of its rows,
    so collinear data (A -> 0, a line) need no division. The radius is
    ``sqrt(a^2 + b^2 + Mz - 2 eta)``; Taubin's has no ``-2 eta``.
    """
    mxx, mxy, myy, mxz, myz, mzz = m
    mz = mxx + myy
    var_z = mzz - mz * mz
    cov_xy = mxx * myy - mxy * mxy
    q0 = mxz * mxz * myy - 2.0 * mxz * mxy * myz + myz * myz * mxx
    # p(eta) = -det K(eta) = a0 + a1 eta + a2 eta^2 + 4 eta^4
    a2 = 4.0 * cov_xy - 3.0 * mz * mz - mzz
    a1 = var_z * mz + 4.0 * cov_xy * mz - mxz * mxz - myz * myz
    a0 = q0 - var_z * cov_xy
    eta, y = 0.0, a0
    for _ in range(40):
        dy = a1 + eta * (2.0 * a2 + 16.0 * eta * eta)
        if dy == 0.0:
            break
        eta_new = eta - y / dy
        if not math.isfinite(eta_new) or eta_new == eta:
            break
        y_new = a0 + eta_new * (a1 + eta_new * (a2 + 4.0 * eta_new * eta_new))
        if abs(y_new) >= abs(y):
            break
        eta, y = eta_new, y_new
    if not (eta >= -1e-12 and abs(y) <= 1e-9 * (abs(a0) + abs(a1) + abs(a2) + 4.0)):
        # Newton did not land on a root (not seen in tests): take it from all roots.
        roots = np.roots([4.0, 0.0, a2, a1, a0])
        real = sorted(r.real for r in roots if abs(r.imag) <= 1e-9 and r.real >= -1e-12)
        if not real:
            return None
        eta = real[0]
    eta = max(eta, 0.0)
    k11 = var_z - 4.0 * mz * eta - 4.0 * eta * eta
    k22 = mxx - eta
    k33 = myy - eta
    r1 = (k11, mxz, myz)
    r2 = (mxz, k22, mxy)
    r3 = (myz, mxy, k33)
    best, best_norm = None, 0.0
    for u, w in ((r1, r2), (r1, r3), (r2, r3)):
        cr = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
        nrm = cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]
        if nrm > best_norm:
            best, best_norm = cr, nrm
    row_scale = max(abs(k11), abs(mxz), abs(myz), abs(k22), abs(mxy), abs(k33))
    if best is None or best_norm <= (1e-10 * row_scale * row_scale) ** 2:
        return None   # K has rank <= 1: fewer than three distinct points
    a, b, c = best
    return a, b, c, (2.0 * eta - mz) * a


def _anchor_from_implicit(a, b, c, d, prep: _Prepared):
    """Free-fit form (anchor, normal, k >= 0) of ``a z + b x + c y + d = 0`` (scaled).

    The anchor is the curve point nearest the origin (the data centroid), on the line
    from the origin along the gradient ``(b, c)``. When the origin is the centre
    (gradient 0) the direction of the first data point is used. None for an imaginary
    circle.
    """
    disc = b * b + c * c - 4.0 * a * d
    if not disc > 0.0 or not math.isfinite(disc):
        return None
    inv = 1.0 / math.sqrt(disc)
    a, b, c, d = a * inv, b * inv, c * inv, d * inv
    gn = math.hypot(b, c)
    if gn > 1e-12:
        gx, gy = b / gn, c / gn
    else:
        fx, fy = prep.first_point()
        fn = math.hypot(fx, fy)
        gx, gy = (fx / fn, fy / fn) if fn > 0.0 else (1.0, 0.0)
    t = -2.0 * d / (1.0 + gn)              # root of a t^2 + gn t + d = 0 nearest 0
    k = 2.0 * a
    if k >= 0.0:
        nx, ny = -gx, -gy
    else:
        nx, ny, k = gx, gy, -k
    if k < _ZERO_CURVATURE_SCALED:
        k = 0.0
    return (t * gx, t * gy), (nx, ny), k


def _implicit_from_anchor(a, n, k):
    """Coefficients (A, B, C, D) of the curve (anchor a, normal n, curvature k)."""
    ax, ay = a
    nx, ny = n
    return (0.5 * k, -(k * ax + nx), -(k * ay + ny),
            0.5 * k * (ax * ax + ay * ay) + ax * nx + ay * ny)


def _row_matrix(a, n, k, s, lm):
    """Rows g, 1 + k g, 1 - k w.n, then w.t and |w|^2 (lm) or -k w.t, for the rows ``v``.

    (a, n, k) are in scaled coordinates; the columns are divided by (1, s, s, s^2) so
    that ``matrix @ v`` evaluates them at the scaled points.
    """
    ax, ay = a
    nx, ny = n
    i1 = 1.0 / s
    i2 = i1 * i1
    an = ax * nx + ay * ny
    at = ay * nx - ax * ny
    aa = ax * ax + ay * ay
    g0 = k * aa + 2.0 * an
    g1 = -2.0 * (k * ax + nx) * i1
    g2 = -2.0 * (k * ay + ny) * i1
    rows = [g0, g1, g2, k * i2,
            1.0 + k * g0, k * g1, k * g2, k * k * i2,
            1.0 + k * an, -k * nx * i1, -k * ny * i1, 0.0]
    if lm:
        rows += [-at, -ny * i1, nx * i1, 0.0, aa, -2.0 * ax * i1, -2.0 * ay * i1, i2]
        return np.array(rows).reshape(5, 4)
    rows += [k * at, k * ny * i1, -k * nx * i1, 0.0]
    return np.array(rows).reshape(4, 4)


def _gram(v, matrix):
    """Gram matrix (nested list) of ``[d, J_delta, -J_phi, 2 J_k]`` over the points.

    d is the signed orthogonal distance; with ``r = sqrt(1 + k g) = 1 + k d`` the exact
    derivatives are ``(1 - k w.n)/r`` (anchor shift along n), ``-(w.t)/r`` (normal
    angle) and ``(|w|^2 - d^2)/(2 r)`` (curvature). ``h[0][0] = sum d^2``.
    """
    e = matrix.dot(v)
    q = np.abs(e[1])
    root = np.sqrt(q)
    d = e[0] / (1.0 + root)
    e[1] = d * root
    e[4] -= d * d
    x = e[1:]
    return (x * (1.0 / q)).dot(x.T).tolist()


def _solve3(h, lam):
    """Solve ``(H + lam diag H) x = -b`` for the 3x3 block of the Gram ``h``."""
    f = 1.0 + lam
    a11, a22, a33 = h[1][1] * f, h[2][2] * f, h[3][3] * f
    a12, a13, a23 = h[1][2], h[1][3], h[2][3]
    b1, b2, b3 = -h[0][1], -h[0][2], -h[0][3]
    c11 = a22 * a33 - a23 * a23
    c12 = a13 * a23 - a12 * a33
    c13 = a12 * a23 - a13 * a22
    det = a11 * c11 + a12 * c12 + a13 * c13
    if not det > 1e-300 or not math.isfinite(det):
        return None
    c22 = a11 * a33 - a13 * a13
    c23 = a12 * a13 - a11 * a23
    c33 = a11 * a22 - a12 * a12
    inv = 1.0 / det
    return ((c11 * b1 + c12 * b2 + c13 * b3) * inv,
            (c12 * b1 + c22 * b2 + c23 * b3) * inv,
            (c13 * b1 + c23 * b2 + c33 * b3) * inv,
            c11 * inv, c22 * inv, c33 * inv)


def _free_result(prep: _Prepared, method: str, a, n, k) -> CircleFit:
    """Quality figures of the curve (a, n, k) in scaled coordinates; a CircleFit in m.

    rms from the exact orthogonal residuals; arc span from the angles of the points at
    the centre; curvature uncertainty ``sigma^2 [(J^T J)^-1]_kk`` with
    ``sigma^2 = sum d^2 / (n - 3)`` and J, the derivatives of d in (anchor shift, normal
    angle, curvature), taken at the foot points, where ``J^T J`` is a quadratic form in
    the moments.
    """
    s = prep.s
    e = _row_matrix(a, n, k, s, False).dot(prep.v)
    d = e[0] / (1.0 + np.sqrt(np.abs(e[1])))
    sum_d2 = float(d.dot(d))
    npts = prep.n
    if k != 0.0:
        ang = np.arctan2(e[3], e[2]).tolist()   # angles at the centre from the anchor
        span = max(ang) - min(ang)
    else:
        span = 0.0
    if npts > 3:
        mxx, mxy, myy, mxz, myz, mzz = prep.m
        mz = mxx + myy
        ax, ay = a
        nx, ny = n
        an = ax * nx + ay * ny
        at = ay * nx - ax * ny
        # Columns J_delta, J_phi, J_k over the basis (1, x, y, z) (at the foot points):
        # p = (1 + k a.n, -k nx, -k ny, 0), q = (-a.t, -ny, nx, 0), r = (|a|^2/2, -ax, -ay, 1/2)
        # and (J^T J)/n = [u.S.w] with S the moment matrix of (1, x, y, z).
        p0, p1, p2 = 1.0 + k * an, -k * nx, -k * ny
        q0, q1, q2 = -at, -ny, nx
        r0, r1, r2, r3 = 0.5 * (ax * ax + ay * ay), -ax, -ay, 0.5
        sp0, sp1, sp2, sp3 = (p0, mxx * p1 + mxy * p2, mxy * p1 + myy * p2,
                              mz * p0 + mxz * p1 + myz * p2)
        sq1, sq2 = mxx * q1 + mxy * q2, mxy * q1 + myy * q2
        sr0 = r0 + mz * r3
        sr1 = mxx * r1 + mxy * r2 + mxz * r3
        sr2 = mxy * r1 + myy * r2 + myz * r3
        sr3 = mz * r0 + mxz * r1 + myz * r2 + mzz * r3
        j00 = p0 * sp0 + p1 * sp1 + p2 * sp2
        j01 = q0 * sp0 + q1 * sp1 + q2 * sp2
        j02 = r0 * sp0 + r1 * sp1 + r2 * sp2 + r3 * sp3
        j11 = q0 * q0 + q1 * sq1 + q2 * sq2
        j12 = q0 * sr0 + q1 * sr1 + q2 * sr2
        j22 = r0 * sr0 + r1 * sr1 + r2 * sr2 + r3 * sr3
        cof = j00 * j11 - j01 * j01
        det = (j00 * (j11 * j22 - j12 * j12) - j01 * (j01 * j22 - j12 * j02)
               + j02 * (j01 * j12 - j11 * j02))
        if det > 0.0 and cof >= 0.0:
            std = math.sqrt(sum_d2 / (npts - 3) * cof / det / npts) / s
        else:
            std = math.inf
    else:
        std = math.inf
    cx, cy = prep.c
    return CircleFit(True, "", method, k / s, _frozen2(cx + s * a[0], cy + s * a[1]),
                     _frozen2(n[0], n[1]), s * math.sqrt(sum_d2 / npts), std, span, npts)


def _hyper_curve(prep: _Prepared):
    """(anchor, normal, k) of the Hyper fit in scaled coordinates, or None."""
    coef = _hyper_coefficients(prep.m)
    if coef is None:
        return None
    return _anchor_from_implicit(*coef, prep)


@_reject_exact_lines
def fit_hyper(points_m: np.ndarray) -> CircleFit:
    """Algebraic Hyper circle fit (Al-Sharadqah & Chernov 2009).

    The points are centred on their centroid and scaled by their RMS distance to it; the
    generalised eigenproblem ``M A = eta N_hyper A`` is reduced to a quartic in eta solved
    by Newton's method (see ``_hyper_coefficients``). Exactly collinear data determine no
    circle and give the failure value "collinear points"; nearly flat (noisy) data give a
    curvature near 0.

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Points (m), n >= 3.

    Returns
    -------
    CircleFit
        ``method="hyper"``, curvature >= 0, anchor = curve point nearest the centroid.
        Falsy with a reason for < 3 points, non-finite or duplicate points.
    """
    prep = _prepare(points_m, "hyper")
    if isinstance(prep, CircleFit):
        return prep
    curve = _hyper_curve(prep)
    if curve is None:
        return _failure("hyper", "duplicate points", prep.n)
    return _free_result(prep, "hyper", *curve)


@_reject_exact_lines
def fit_geometric(points_m: np.ndarray, initial: CircleFit | None = None,
                  max_iterations: int = 50) -> CircleFit:
    """Orthogonal-distance (geometric) circle fit by Levenberg-Marquardt.

    Minimises ``sum d_i^2`` over (anchor shift along the normal, normal angle, signed
    curvature) with ``d`` the exact orthogonal distance (module docstring). A straight
    line is the regular point k = 0 of this parametrisation, so nearly flat data converge
    to k ~ 0 instead of running off to R -> infinity (Chernov & Lesort 2005). Works in
    centred, scaled coordinates; stops when a step is below 2 % of the parameters'
    standard deviations (or 1e-10 of the data scale).

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Points (m), n >= 3.
    initial : CircleFit, optional
        Starting curve (any method); the Hyper fit when None or falsy.
    max_iterations : int
        Maximum LM iterations.

    Returns
    -------
    CircleFit
        ``method="geometric"``, curvature >= 0, anchor = curve point nearest the
        centroid. Falsy with a reason for bad data, and "did not converge" when the
        iteration limit is hit while still improving.
    """
    method = "geometric"
    prep = _prepare(points_m, method)
    if isinstance(prep, CircleFit):
        return prep
    s = prep.s
    curve = None
    if initial is not None and initial.ok:
        k0 = initial.curvature_per_m * s
        ax0 = (float(initial.anchor_m[0]) - prep.c[0]) / s
        ay0 = (float(initial.anchor_m[1]) - prep.c[1]) / s
        n0 = (float(initial.normal[0]), float(initial.normal[1]))
        if all(map(math.isfinite, (k0, ax0, ay0) + n0)):
            curve = _anchor_from_implicit(*_implicit_from_anchor((ax0, ay0), n0, k0), prep)
    if curve is None:
        curve = _hyper_curve(prep)
        if curve is None:
            return _failure(method, "duplicate points", prep.n)
    # E8: algebraic (Hyper) start, then the geometric (orthogonal-distance) refinement
    a, n, k = curve
    v = prep.v
    h = _gram(v, _row_matrix(a, n, k, s, True))
    cost = h[0][0]
    tiny = 1e-28 * prep.n
    dof = prep.n - 3
    lam = 1e-3
    converged = cost <= tiny
    it = 0
    while not converged and it < max_iterations and math.isfinite(cost):
        it += 1
        sol = _solve3(h, lam)
        if sol is None:
            lam *= 10.0
            converged = lam > 1e12
            continue
        delta, dphi_neg, dk_half, v11, v22, v33 = sol
        sigma2 = cost / dof if dof > 0 else 0.0
        f = (1.0 + lam) * _STAT_TOL * _STAT_TOL * sigma2   # (tol sigma)^2, undamped
        small = (delta * delta <= max(f * v11, 1e-20)
                 and dphi_neg * dphi_neg <= max(f * v22, 1e-20)
                 and dk_half * dk_half <= max(f * v33, 1e-20))
        c, sn = math.cos(dphi_neg), -math.sin(dphi_neg)
        nx, ny = n
        a_new = (a[0] + delta * nx, a[1] + delta * ny)
        n_new = (c * nx - sn * ny, sn * nx + c * ny)
        k_new = k + 2.0 * dk_half
        if small:                                 # negligible step: take it, stop
            a, n, k = a_new, n_new, k_new
            converged = True
            break
        h_new = _gram(v, _row_matrix(a_new, n_new, k_new, s, True))
        cost_new = h_new[0][0]
        if cost_new <= cost:
            flat = cost - cost_new <= 1e-13 * cost
            a, n, k, h, cost = a_new, n_new, k_new, h_new, cost_new
            lam = max(lam * 0.1, 1e-12)
            converged = flat or cost <= tiny
        else:
            lam *= 10.0
            converged = lam > 1e12     # no descent left at rounding level: at the minimum
    if not converged or not math.isfinite(cost):
        return _failure(method, "did not converge", prep.n)
    curve = _anchor_from_implicit(*_implicit_from_anchor(a, n, k), prep)
    if curve is None:
        return _failure(method, "did not converge", prep.n)
    return _free_result(prep, method, *curve)


@_reject_exact_lines
def fit_tangent(points_m: np.ndarray, contact_m: np.ndarray, normal: np.ndarray,
                max_iterations: int = 20, contact_std_m: float | None = 0.0) -> CircleFit:
    """Curvature of the circle tangent to the fingertip at the current contact.

    The circle passes through ``contact_m`` with its centre on ``contact + t * normal``:
    one unknown, the signed curvature k (centre ``contact + normal / k``; k > 0 when the
    centre is on the +normal side, k < 0 for a concave outline, 0 for a straight edge).
    Start: linear least squares of ``k |w|^2 - 2 w.n = 0`` (w = p - contact; exact on
    noise-free data); then Gauss-Newton on the exact orthogonal distances, with step
    halving, until a step is below 2 % of the curvature's standard deviation.

    Parameters
    ----------
    points_m : array_like, shape (n, 2)
        Points (m), n >= 2 (the contact itself may be among them).
    contact_m : array_like, shape (2,)
        Contact point (m), on the fitted circle by construction.
    normal : array_like, shape (2,)
        Normal at the contact (normalised here), e.g. the pad's inward normal.
    max_iterations : int
        Maximum Gauss-Newton iterations.
    contact_std_m : float or None
        1-sigma uncertainty of the contact per axis (m), added to ``curvature_std_per_m``
        through the curvature's sensitivity to a shift of the contact (the circle is forced
        through it, so its error moves the curvature: on a few degrees of arc a contact off
        by the data noise changes the curvature by tens of percent). 0 (default): the
        contact is exact. None: the contact is a measured point like the others; its
        uncertainty is taken as the residual RMS.

    Returns
    -------
    CircleFit
        ``method="tangent"``, ``anchor_m = contact_m``, ``normal`` = the unit normal.
        Falsy with a reason for < 2 points, non-finite data, all points at the contact.
    """
    method = "tangent"
    pts = _as_points(points_m)
    npts = pts.shape[0]
    if npts < 2:
        return _failure(method, "too few points", npts)
    contact = np.asarray(contact_m, dtype=float).reshape(2)
    cx, cy = contact.tolist()
    nx, ny = np.asarray(normal, dtype=float).reshape(2).tolist()
    nn = math.hypot(nx, ny)
    if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(nn) and nn > 0.0):
        return _failure(method, "non-finite contact or normal", npts)
    nx, ny = nx / nn, ny / nn
    mx, my = _mean_weights(npts).dot(pts).tolist()
    if not (math.isfinite(mx) and math.isfinite(my)):
        return _failure(method, "non-finite points" if not np.isfinite(pts).all()
                        else "coordinates too large", npts)
    # rows w.n, w.t of the points relative to the contact
    wn, wt = np.array(((nx, ny), (-ny, nx))).dot((pts - contact).T)
    ww = wn * wn + wt * wt
    mww = float(_mean_weights(npts).dot(ww))
    if not math.isfinite(mww):
        return _failure(method, "coordinates too large", npts)
    s = math.sqrt(mww)
    if s == 0.0 or s <= _DUPLICATE_REL * max(abs(cx), abs(cy)):
        return _failure(method, "duplicate points", npts)
    wn2 = wn + wn
    k = float(ww.dot(wn2)) / float(ww.dot(ww))
    tol2 = (_STEP_TOL / s) ** 2
    tiny = 1e-28 * npts * s * s

    def evaluate(kk):
        g = kk * ww - wn2
        root = np.sqrt(np.abs(kk * g + 1.0))
        d = g / (1.0 + root)
        jac = (ww - d * d) / (root + root)
        return d, jac, float(d.dot(d)), root

    d, jac, cost, root = evaluate(k)
    jj = float(jac.dot(jac))
    converged = cost <= tiny
    it = 0
    while not converged and it < max_iterations:
        it += 1
        if not jj > 0.0 or not math.isfinite(jj):
            break
        step = -float(jac.dot(d)) / jj
        if step * step <= max(_STAT_TOL * _STAT_TOL * cost / (npts - 1) / jj, tol2):
            k += step                              # negligible step: take it, stop
            converged = True
            break
        for _ in range(30):                        # halve the step until it descends
            d_new, jac_new, cost_new, root_new = evaluate(k + step)
            if cost_new <= cost:
                break
            step *= 0.5
        else:
            converged = True                       # no descent at rounding level
            break
        k += step
        d, jac, cost, root = d_new, jac_new, cost_new, root_new
        jj = float(jac.dot(jac))
        converged = cost <= tiny
    if not converged or not math.isfinite(k) or not math.isfinite(cost):
        return _failure(method, "did not converge", npts)
    if abs(k) * s < _ZERO_CURVATURE_SCALED:
        k = 0.0
    if jj > 0.0:
        var_k = cost / (npts - 1) / jj
        if contact_std_m != 0.0:
            sc = math.sqrt(cost / (npts - 1)) if contact_std_m is None else float(contact_std_m)
            # dk/d(contact shift) = -sum(J_k J_shift) / sum(J_k^2), with the derivatives
            # of d for a shift along n, (1 - k w.n)/r, and along t, -k (w.t)/r
            jr = jac / root
            dk_n = float(jr.dot(1.0 - k * wn)) / jj
            dk_t = k * float(jr.dot(wt)) / jj
            var_k += (dk_n * dk_n + dk_t * dk_t) * sc * sc
        std = math.sqrt(var_k)
    else:
        std = math.inf
    if k != 0.0:
        # angle at the centre from the contact: atan2(-k w.t, 1 - k w.n), up to a sign
        ang = np.arctan2(wt, (1.0 / k - wn) if k > 0.0 else (wn - 1.0 / k)).tolist()
        span = max(ang) - min(ang)
    else:
        span = 0.0
    return CircleFit(True, "", method, k, _frozen2(cx, cy), _frozen2(nx, ny),
                     math.sqrt(cost / npts), std, span, npts)


def fit_circle(points_m: np.ndarray, method: str, contact_m: np.ndarray | None = None,
               normal: np.ndarray | None = None,
               contact_std_m: float | None = 0.0) -> CircleFit:
    """Dispatch to :func:`fit_hyper`, :func:`fit_geometric` or :func:`fit_tangent`.

    ``contact_std_m`` is passed to :func:`fit_tangent` (use None when the contact is the
    newest measured point of the window); the free fits ignore it.

    Raises
    ------
    ValueError
        For an unknown method, or "tangent" without ``contact_m`` and ``normal``
        (programming errors; bad data never raise).
    """
    if method == "hyper":
        return fit_hyper(points_m)
    if method == "geometric":
        return fit_geometric(points_m)
    if method == "tangent":
        if contact_m is None or normal is None:
            raise ValueError('method "tangent" needs contact_m and normal')
        return fit_tangent(points_m, contact_m, normal, contact_std_m=contact_std_m)
    raise ValueError(f"unknown fit method {method!r}; expected one of {FIT_METHODS}")


def is_usable(fit: CircleFit, min_sigmas: float = 6.0, max_rms_curvature: float = 0.1) -> bool:
    """Whether a fit's own quality figures say its radius is determined by the data.

    ``ok`` only says the computation succeeded. A caller that needs a radius (E8: else
    fall back to the virtual circumference) should also require

    * ``|curvature| >= min_sigmas * curvature_std_per_m``: the curvature is well clear of
      zero (false for straight edges, k ~ 0, and for short arcs at high noise). The margin
      is large because accepting only the fits whose curvature came out large selects
      over-estimates when the data barely determine it: on the benchmark's arcs
      (``python -m tactile_cli.bench fit``) 4 sigmas still let 3 % of the 20 deg / 0.5 mm
      free fits through with the radius off by more than 50 %, 6 sigmas none;
    * ``rms_m * |curvature| <= max_rms_curvature``: the residuals are small against the
      radius, where the uncertainty (a linearisation) is valid. On a few degrees of arc at
      high noise a free fit can return a circle about the size of the noise cloud, with a
      small linearised uncertainty; this test rejects it.

    Parameters
    ----------
    fit : CircleFit
    min_sigmas : float
        Smallest accepted ``|curvature| / curvature_std``.
    max_rms_curvature : float
        Largest accepted ``rms * |curvature|`` (rms / radius).

    Returns
    -------
    bool
    """
    k = abs(fit.curvature_per_m)
    return bool(fit.ok and k >= min_sigmas * fit.curvature_std_per_m
                and fit.rms_m * k <= max_rms_curvature)


# --------------------------------------------------------------------------------------
# Windows and object-frame mapping
# --------------------------------------------------------------------------------------


def push_window(window_m: np.ndarray, point_m: np.ndarray, size: int) -> np.ndarray:
    """Append a point to a sliding window of the last ``size`` points.

    E7: the fits use a sliding window of the last m mapped points per finger (m = 30).

    Parameters
    ----------
    window_m : array_like, shape (n, 2)
        Current window, oldest first; may be empty, shape (0, 2).
    point_m : array_like, shape (2,)
        New point.
    size : int
        Window length, >= 1 (ValueError otherwise: a programming error).

    Returns
    -------
    numpy.ndarray
        A new (min(n + 1, size), 2) array; the inputs are not modified.
    """
    if size < 1:
        raise ValueError(f"window size must be >= 1, got {size}")
    # E7: a sliding window of the last `size` mapped points (m = 30 in the paper's runs)
    win = np.asarray(window_m, dtype=float).reshape(-1, 2)
    keep = min(win.shape[0], size - 1)
    out = np.empty((keep + 1, 2))
    out[:keep] = win[win.shape[0] - keep:]
    out[keep] = np.asarray(point_m, dtype=float).reshape(2)
    return out
