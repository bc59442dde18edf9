"""The slide's tilt functions and a certified search for their first root along the sweep.

Units: m = g = 1, half-diagonal 1. See docs/disc3d.md ("Bounce accumulation and the slide").

On a segment of the tilt alpha ([a_flat, pi/2] with c_s = +1 or [pi/2, pi - a_flat] with
c_s = -1; ``disc_slide``) the slide is one degree of freedom with

    K(alpha) = E_red - V(alpha) = (I1 + g'^2) alpha_dot^2 / 2,    V = g + q^2 / (2 I1),
    g = c_s h cos(alpha) + R sin(alpha),  q = (L_z - b cos alpha) / sin alpha,
    N = 1 + (-2 I1 g K / M - g' V') / M,  M = I1 + g'^2   (g'' = -g),

and the slide ends at the first root of K (a turning point) or of N (a lift-off), if any,
before the segment's end (a cusp). ``first_root`` finds it with certified enclosures of
K and of F = N M^2 (same sign as N, a polynomial in g, g', K, V', M) over alpha-intervals:

* natural interval extensions, tight because on a segment cos alpha, sin alpha, the
  half-angle sine/cosine, L_z - b cos alpha and b - L_z cos alpha are monotone (ranges from
  the two ends), g' is decreasing (g'' = -g < 0) and g is concave (range: the ends, and its
  maximum sqrt(h^2 + R^2) where g' = 0 if that lies inside);
* mean-value forms f(alpha) >= f(x) + min(0, min sigma f') |alpha - x| with enclosures of
  K' = -V' and F' (from V'' and q''), which converge quadratically near a simple root;
* every interval operation is rounded outward by 2 ulps relative plus 1e-300 absolute
  (numba has no directed rounding), and libm's sin/cos (< 1 ulp) are widened the same way.
"""

import math

from numba import njit

_U = 2.0 ** -51          # outward rounding per interval operation: 2 ulps relative
_TINY = 1e-300           # and an absolute floor for underflow
TOL_ROOT = 2.0 ** -30    # the tolerance of the sweep, relative to the distance to the nearest pole


@njit(cache=True, inline="always")
def tilt_terms(al, cs, h, r, i1, lz, b, ered):
    """(K, N, g, g', M, q, V') at tilt al: K = E_red - V (kinetic energy of the tilt), N the normal force."""
    ca, sa = math.cos(al), math.sin(al)
    g = cs * h * ca + r * sa
    g1 = -cs * h * sa + r * ca
    # L_z - b cos(alpha), written without cancellation near the segment's face-flat end
    if cs > 0.0:
        sh = math.sin(0.5 * al)
        num = (lz - b) + 2.0 * b * sh * sh
    else:
        ch = math.cos(0.5 * al)
        num = (lz + b) - 2.0 * b * ch * ch
    if sa > 0.0:
        q = num / sa
        q1 = (b - lz * ca) / (sa * sa)
    elif num == 0.0:
        q, q1 = 0.0, 0.0
    else:
        q, q1 = math.inf, 0.0
    v = g + 0.5 * q * q / i1
    v1 = g1 + q * q1 / i1
    k = ered - v
    m = i1 + g1 * g1
    ad2 = 2.0 * max(k, 0.0) / m
    n = 1.0 + (-g * ad2 * i1 - g1 * v1) / m            # g'' = -g
    return k, n, g, g1, m, q, v1


@njit(cache=True)
def bisect_root(lo, hi, which, cs, h, r, i1, lz, b, ered):
    """Bisect K (which = 0) or N (which = 1) between lo (>= 0) and hi (< 0); returns (lo, hi)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid == lo or mid == hi:
            break
        k, n, _, _, _, _, _ = tilt_terms(mid, cs, h, r, i1, lz, b, ered)
        f = k if which == 0 else n
        if f >= 0.0:
            lo = mid
        else:
            hi = mid
    return lo, hi


# ---- interval arithmetic, rounded outward ---------------------------------------------------

@njit(cache=True, inline="always")
def _out(lo, hi):
    return lo - abs(lo) * _U - _TINY, hi + abs(hi) * _U + _TINY


@njit(cache=True, inline="always")
def _add(alo, ahi, blo, bhi):
    return _out(alo + blo, ahi + bhi)


@njit(cache=True, inline="always")
def _sub(alo, ahi, blo, bhi):
    return _out(alo - bhi, ahi - blo)


@njit(cache=True, inline="always")
def _mul(alo, ahi, blo, bhi):
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return _out(min(p1, p2, p3, p4), max(p1, p2, p3, p4))


@njit(cache=True, inline="always")
def _scale(c, lo, hi):
    return _out(c * lo, c * hi) if c >= 0.0 else _out(c * hi, c * lo)


@njit(cache=True, inline="always")
def _sq(lo, hi):
    if lo >= 0.0:
        return _out(lo * lo, hi * hi)
    if hi <= 0.0:
        return _out(hi * hi, lo * lo)
    return 0.0, max(lo * lo, hi * hi) * (1.0 + _U) + _TINY


@njit(cache=True, inline="always")
def _div(alo, ahi, dlo, dhi):
    """a / d for a denominator interval with dlo > 0."""
    p1, p2, p3, p4 = alo / dlo, alo / dhi, ahi / dlo, ahi / dhi
    return _out(min(p1, p2, p3, p4), max(p1, p2, p3, p4))


@njit(cache=True, inline="always")
def _hull(alo, ahi, blo, bhi):
    return min(alo, blo), max(ahi, bhi)


@njit(cache=True, inline="always")
def _ends(al, cs, lz, b):
    """Enclosures at the float al of cos, sin, the half-angle u (sin(al/2) if c_s > 0, else
    cos(al/2)), L_z - b cos al and b - L_z cos al (the last two without cancellation at the pole)."""
    clo, chi = _out(math.cos(al), math.cos(al))
    slo, shi = _out(math.sin(al), math.sin(al))
    if cs > 0.0:
        u = math.sin(0.5 * al)
    else:
        u = math.cos(0.5 * al)
    ulo, uhi = _out(u, u)
    u2lo, u2hi = _sq(ulo, uhi)
    # c_s = +1: cos = 1 - 2u^2; c_s = -1: cos = 2u^2 - 1
    alo, ahi = _out(lz - cs * b, lz - cs * b)
    tlo, thi = _scale(2.0 * cs * b, u2lo, u2hi)
    nlo, nhi = _add(alo, ahi, tlo, thi)
    alo, ahi = _out(b - cs * lz, b - cs * lz)
    tlo, thi = _scale(2.0 * cs * lz, u2lo, u2hi)
    dlo, dhi = _add(alo, ahi, tlo, thi)
    return clo, chi, slo, shi, ulo, uhi, nlo, nhi, dlo, dhi


@njit(cache=True)
def enclose(lo, hi, cs, h, r, i1, lz, b, ered):
    """Enclosures over alpha in [lo, hi] (within one segment) of K, K', F = N M^2 and F'.

    Returns (k_lo, k_hi, kp_lo, kp_hi, f_lo, f_hi, fp_lo, fp_hi). Valid where sin alpha > 0.
    """
    c1lo, c1hi, s1lo, s1hi, u1lo, u1hi, n1lo, n1hi, d1lo, d1hi = _ends(lo, cs, lz, b)
    c2lo, c2hi, s2lo, s2hi, u2lo, u2hi, n2lo, n2hi, d2lo, d2hi = _ends(hi, cs, lz, b)
    # monotone on the segment: the ranges are the hulls of the two ends
    clo, chi = _hull(c1lo, c1hi, c2lo, c2hi)
    slo, shi = _hull(s1lo, s1hi, s2lo, s2hi)
    ulo, uhi = _hull(u1lo, u1hi, u2lo, u2hi)
    nlo, nhi = _hull(n1lo, n1hi, n2lo, n2hi)            # L_z - b cos alpha
    dlo, dhi = _hull(d1lo, d1hi, d2lo, d2hi)            # b - L_z cos alpha
    csh = cs * h
    # g concave: min at an end, max at the ends or sqrt(h^2 + R^2) where g' = 0
    alo, ahi = _scale(csh, c1lo, c1hi)
    blo, bhi = _scale(r, s1lo, s1hi)
    ga_lo, ga_hi = _add(alo, ahi, blo, bhi)
    alo, ahi = _scale(csh, c2lo, c2hi)
    blo, bhi = _scale(r, s2lo, s2hi)
    gb_lo, gb_hi = _add(alo, ahi, blo, bhi)
    glo, ghi = _hull(ga_lo, ga_hi, gb_lo, gb_hi)
    a_top = math.atan2(r, csh)
    if lo - 1e-12 <= a_top <= hi + 1e-12:
        ghi = max(ghi, math.hypot(h, r) * (1.0 + _U))
    # g' decreasing (g'' = -g < 0): g'(hi) <= g' <= g'(lo)
    alo, ahi = _scale(-csh, s1lo, s1hi)
    blo, bhi = _scale(r, c1lo, c1hi)
    _, g1hi = _add(alo, ahi, blo, bhi)
    alo, ahi = _scale(-csh, s2lo, s2hi)
    blo, bhi = _scale(r, c2lo, c2hi)
    g1lo, _ = _add(alo, ahi, blo, bhi)
    # q = (L_z - b cos)/sin, q' = (b - L_z cos)/sin^2, q'' = (L_z (1 + cos^2) - 2 b cos)/sin^3
    qlo, qhi = _div(nlo, nhi, slo, shi)
    s2lo_, s2hi_ = _sq(slo, shi)
    q1lo, q1hi = _div(dlo, dhi, s2lo_, s2hi_)
    # L_z (1 + cos^2) - 2 b cos = 2 (L_z - c_s b) c_s cos + 4 L_z u^4 (u the half-angle term)
    alo, ahi = _scale(2.0 * cs * (lz - cs * b), clo, chi)
    u2lo, u2hi = _sq(ulo, uhi)
    u4lo, u4hi = _sq(u2lo, u2hi)
    blo, bhi = _scale(4.0 * lz, u4lo, u4hi)
    ddlo, ddhi = _add(alo, ahi, blo, bhi)
    s3lo, s3hi = _mul(s2lo_, s2hi_, slo, shi)
    q2lo, q2hi = _div(ddlo, ddhi, s3lo, s3hi)
    # V = g + q^2/(2 I1), V' = g' + q q'/I1, V'' = -g + (q'^2 + q q'')/I1
    alo, ahi = _sq(qlo, qhi)
    alo, ahi = _scale(0.5 / i1, alo, ahi)
    vlo, vhi = _add(glo, ghi, alo, ahi)
    alo, ahi = _mul(qlo, qhi, q1lo, q1hi)
    alo, ahi = _scale(1.0 / i1, alo, ahi)
    v1lo, v1hi = _add(g1lo, g1hi, alo, ahi)
    alo, ahi = _sq(q1lo, q1hi)
    blo, bhi = _mul(qlo, qhi, q2lo, q2hi)
    alo, ahi = _add(alo, ahi, blo, bhi)
    alo, ahi = _scale(1.0 / i1, alo, ahi)
    v2lo, v2hi = _sub(alo, ahi, glo, ghi)
    klo, khi = _sub(ered, ered, vlo, vhi)
    kplo, kphi = -v1hi, -v1lo
    # M = I1 + g'^2; F = M^2 - 2 I1 g K - g' V' M
    alo, ahi = _sq(g1lo, g1hi)
    mlo, mhi = _add(i1, i1, alo, ahi)
    m2lo, m2hi = _sq(mlo, mhi)
    gklo, gkhi = _mul(glo, ghi, klo, khi)
    gklo, gkhi = _scale(2.0 * i1, gklo, gkhi)
    gvlo, gvhi = _mul(g1lo, g1hi, v1lo, v1hi)              # g' V'
    gvmlo, gvmhi = _mul(gvlo, gvhi, mlo, mhi)
    alo, ahi = _sub(m2lo, m2hi, gklo, gkhi)
    flo, fhi = _sub(alo, ahi, gvmlo, gvmhi)
    # F' = -4 M g g' - 2 I1 g' K + 2 I1 g V' + g V' M - g' V'' M + 2 g g'^2 V'
    gg1lo, gg1hi = _mul(glo, ghi, g1lo, g1hi)
    t1lo, t1hi = _mul(mlo, mhi, gg1lo, gg1hi)
    t1lo, t1hi = _scale(-4.0, t1lo, t1hi)
    t2lo, t2hi = _mul(g1lo, g1hi, klo, khi)
    t2lo, t2hi = _scale(-2.0 * i1, t2lo, t2hi)
    gv1lo, gv1hi = _mul(glo, ghi, v1lo, v1hi)             # g V'
    t3lo, t3hi = _scale(2.0 * i1, gv1lo, gv1hi)
    t4lo, t4hi = _mul(gv1lo, gv1hi, mlo, mhi)
    t5lo, t5hi = _mul(g1lo, g1hi, v2lo, v2hi)
    t5lo, t5hi = _mul(t5lo, t5hi, mlo, mhi)
    t6lo, t6hi = _mul(gg1lo, gg1hi, gvlo, gvhi)            # g g' . g' V'
    t6lo, t6hi = _scale(2.0, t6lo, t6hi)
    alo, ahi = _add(t1lo, t1hi, t2lo, t2hi)
    alo, ahi = _add(alo, ahi, t3lo, t3hi)
    alo, ahi = _add(alo, ahi, t4lo, t4hi)
    alo, ahi = _sub(alo, ahi, t5lo, t5hi)
    fplo, fphi = _add(alo, ahi, t6lo, t6hi)
    return klo, khi, kplo, kphi, flo, fhi, fplo, fphi


@njit(cache=True, inline="always")
def _mean_value_lo(base, dlo, dhi, sigma, w):
    """Lower bound of f on [x, x + sigma w] from f(x) >= base and f' in [dlo, dhi]."""
    dmin = dlo if sigma > 0.0 else -dhi
    if dmin >= 0.0:
        return base
    return base + dmin * w * (1.0 + _U) - abs(base) * _U - _TINY


@njit(cache=True)
def first_root(a0, a_end, sigma, cs, h, r, i1, lz, b, ered, max_iter):
    """Sweep the tilt from a0 towards a_end (direction sigma) for the first root of K or N.

    Invariant: K >= 0 and N >= 0 on every interval passed, certified by enclosures, except
    "tangency" steps no wider than w_min = TOL_ROOT * min(x, pi - x) with K, N >= 0 at both
    ends (where no enclosure can certify: a double root). Returns (status, x, y, k_y, n_y):
    status 0: no root before a_end (x = y = a_end); 1: a root in the bracket [x, y]
    (K(x), N(x) >= 0, K(y) < 0 or N(y) < 0), which is the first one: each function negative
    at y has exactly one root in [x, y] (strictly decreasing there) while the other is
    certified, or |y - x| <= w_min; -1: max_iter enclosures spent (x the certified part).
    """
    x = a0
    kb, fb = 0.0, 0.0          # lower bounds at x: K, N >= 0 hold there (the start, or certified)
    w = abs(a_end - a0)
    for _ in range(max_iter):
        rem = abs(a_end - x)
        if rem == 0.0:
            return 0, a_end, a_end, 0.0, 0.0
        if w >= rem:
            w, y = rem, a_end
        else:
            y = x + sigma * w
        lo, hi = (x, y) if sigma > 0.0 else (y, x)
        klo, _, kplo, kphi, flo, _, fplo, fphi = enclose(lo, hi, cs, h, r, i1, lz, b, ered)
        k_ok = max(klo, _mean_value_lo(kb, kplo, kphi, sigma, w)) >= 0.0
        f_ok = max(flo, _mean_value_lo(fb, fplo, fphi, sigma, w)) >= 0.0
        if k_ok and f_ok:
            x = y
            kb, fb = _base(x, cs, h, r, i1, lz, b, ered)
            w *= 2.0
            continue
        k_dec = (-kphi if sigma > 0.0 else kplo) > 0.0      # sigma K' < 0 on the interval
        f_dec = (-fphi if sigma > 0.0 else fplo) > 0.0
        w_min = TOL_ROOT * min(x, math.pi - x)
        if (k_ok or k_dec) and (f_ok or f_dec) or w <= w_min:
            ky, ny, _, _, _, _, _ = tilt_terms(y, cs, h, r, i1, lz, b, ered)
            if ky < 0.0 or ny < 0.0:
                if w <= w_min or ((k_ok or ky < 0.0) and (f_ok or ny < 0.0)):
                    return 1, x, y, ky, ny
            elif w <= w_min:                                 # a tangency: step over it
                x = y
                kb, fb = _base(x, cs, h, r, i1, lz, b, ered)
                continue
        w *= 0.5
    return -1, x, x, 0.0, 0.0


@njit(cache=True, inline="always")
def _base(x, cs, h, r, i1, lz, b, ered):
    """Lower bounds of K and F at x for the mean-value forms (>= 0: x is certified)."""
    klo, _, _, _, flo, _, _, _ = enclose(x, x, cs, h, r, i1, lz, b, ered)
    return max(klo, 0.0), max(flo, 0.0)
