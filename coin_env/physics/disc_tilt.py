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
  K' = -V' and F' (from q''), which certify almost up to a simple root;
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
def tilt_end(al, cs, h, r, lz, b):
    """Enclosures at the float al (a tuple of interval ends): cos, sin, u^2 (u = sin(al/2) if
    c_s > 0, else cos(al/2)), L_z - b cos al, b - L_z cos al (both without cancellation at the
    pole: cos = c_s (1 - 2u^2)), g and g'."""
    clo, chi = _out(math.cos(al), math.cos(al))
    slo, shi = _out(math.sin(al), math.sin(al))
    # u^2 = (1 - c_s cos)/2 = sin^2 / (2 (1 + c_s cos)): no cancellation, 1 + c_s cos in [1, 2]
    alo, ahi = _sq(slo, shi)
    dlo, dhi = _scale(2.0 * cs, clo, chi)
    dlo, dhi = _out(2.0 + dlo, 2.0 + dhi)
    u2lo, u2hi = _div(alo, ahi, dlo, dhi)
    alo, ahi = _out(lz - cs * b, lz - cs * b)
    tlo, thi = _scale(2.0 * cs * b, u2lo, u2hi)
    nlo, nhi = _add(alo, ahi, tlo, thi)
    alo, ahi = _out(b - cs * lz, b - cs * lz)
    tlo, thi = _scale(2.0 * cs * lz, u2lo, u2hi)
    dlo, dhi = _add(alo, ahi, tlo, thi)
    alo, ahi = _scale(cs * h, clo, chi)
    tlo, thi = _scale(r, slo, shi)
    glo, ghi = _add(alo, ahi, tlo, thi)
    alo, ahi = _scale(-cs * h, slo, shi)
    tlo, thi = _scale(r, clo, chi)
    g1lo, g1hi = _add(alo, ahi, tlo, thi)
    return (clo, chi, slo, shi, u2lo, u2hi, nlo, nhi, dlo, dhi, glo, ghi, g1lo, g1hi)


@njit(cache=True)
def enclose(e1, e2, c_top, g_top, cs, h, r, i1, lz, b, ered, derivs):
    """Enclosures over alpha between the two ends e1, e2 (``tilt_end`` of lo <= hi, within one
    segment) of K, F = N M^2 and of K', F' if ``derivs`` is 2, or 1 and K or F is not already
    certified >= 0 (0: none). c_top: cos alpha where g' = 0; g_top >= sqrt(h^2 + R^2), g's maximum there.

    Returns (k_lo, k_hi, kp_lo, kp_hi, f_lo, f_hi, fp_lo, fp_hi, with_derivs).
    """
    # monotone on the segment: the ranges are the hulls of the two ends
    clo, chi = _hull(e1[0], e1[1], e2[0], e2[1])
    slo, shi = _hull(e1[2], e1[3], e2[2], e2[3])
    u2lo, u2hi = _hull(e1[4], e1[5], e2[4], e2[5])
    nlo, nhi = _hull(e1[6], e1[7], e2[6], e2[7])        # L_z - b cos alpha
    dlo, dhi = _hull(e1[8], e1[9], e2[8], e2[9])        # b - L_z cos alpha
    # g concave: min at an end, max at the ends or sqrt(h^2 + R^2) where g' = 0
    glo, ghi = _hull(e1[10], e1[11], e2[10], e2[11])
    if e2[0] <= c_top <= e1[1]:                         # cos decreasing: a_top in [lo, hi]
        ghi = max(ghi, g_top)
    # g' decreasing (g'' = -g < 0): g'(hi) <= g' <= g'(lo)
    g1lo, g1hi = e2[12], e1[13]
    # q = (L_z - b cos)/sin, q' = (b - L_z cos)/sin^2
    qlo, qhi = _div(nlo, nhi, slo, shi)
    sslo, sshi = _sq(slo, shi)
    q1lo, q1hi = _div(dlo, dhi, sslo, sshi)
    # V = g + q^2/(2 I1), V' = g' + q q'/I1
    alo, ahi = _sq(qlo, qhi)
    alo, ahi = _scale(0.5 / i1, alo, ahi)
    vlo, vhi = _add(glo, ghi, alo, ahi)
    plo, phi = _mul(qlo, qhi, q1lo, q1hi)                  # P = q q'
    alo, ahi = _scale(1.0 / i1, plo, phi)
    v1lo, v1hi = _add(g1lo, g1hi, alo, ahi)
    klo, khi = _sub(ered, ered, vlo, vhi)
    # M = I1 + g'^2; F = N M^2 = M^2 - 2 I1 g K - g' V' M = I1 M - 2 I1 g K - g' P M / I1,
    # P = q q' (the g'^2 of M - g' V' cancelled by hand: a tighter enclosure)
    alo, ahi = _sq(g1lo, g1hi)
    mlo, mhi = _add(i1, i1, alo, ahi)
    gklo, gkhi = _mul(glo, ghi, klo, khi)
    gklo, gkhi = _scale(2.0 * i1, gklo, gkhi)
    gplo, gphi = _mul(g1lo, g1hi, plo, phi)                # g' P
    alo, ahi = _mul(gplo, gphi, mlo, mhi)
    alo, ahi = _scale(1.0 / i1, alo, ahi)
    tlo, thi = _scale(i1, mlo, mhi)
    tlo, thi = _sub(tlo, thi, gklo, gkhi)
    flo, fhi = _sub(tlo, thi, alo, ahi)
    if derivs == 0 or (derivs == 1 and klo >= 0.0 and flo >= 0.0):
        return klo, khi, 0.0, 0.0, flo, fhi, 0.0, 0.0, False
    # q'' = (L_z (1 + cos^2) - 2 b cos)/sin^3, the numerator = 2 (L_z - c_s b) c_s cos + 4 L_z u^4
    alo, ahi = _scale(2.0 * cs * (lz - cs * b), clo, chi)
    u4lo, u4hi = _sq(u2lo, u2hi)
    tlo, thi = _scale(4.0 * lz, u4lo, u4hi)
    alo, ahi = _add(alo, ahi, tlo, thi)
    s3lo, s3hi = _mul(sslo, sshi, slo, shi)
    q2lo, q2hi = _div(alo, ahi, s3lo, s3hi)
    # P' = q'^2 + q q''
    alo, ahi = _sq(q1lo, q1hi)
    tlo, thi = _mul(qlo, qhi, q2lo, q2hi)
    pplo, pphi = _add(alo, ahi, tlo, thi)
    # F' = -2 I1 g g' - 2 I1 g' K + 2 I1 g V' + (g P M - g' P' M + 2 g g'^2 P) / I1
    # (M' = -2 g g', K' = -V', g'' = -g)
    gg1lo, gg1hi = _mul(glo, ghi, g1lo, g1hi)
    t1lo, t1hi = _scale(-2.0 * i1, gg1lo, gg1hi)
    t2lo, t2hi = _mul(g1lo, g1hi, klo, khi)
    t2lo, t2hi = _scale(-2.0 * i1, t2lo, t2hi)
    t3lo, t3hi = _mul(glo, ghi, v1lo, v1hi)
    t3lo, t3hi = _scale(2.0 * i1, t3lo, t3hi)
    alo, ahi = _mul(glo, ghi, plo, phi)
    t4lo, t4hi = _mul(alo, ahi, mlo, mhi)                  # g P M
    alo, ahi = _mul(g1lo, g1hi, pplo, pphi)
    t5lo, t5hi = _mul(alo, ahi, mlo, mhi)                  # g' P' M
    t6lo, t6hi = _mul(gg1lo, gg1hi, gplo, gphi)            # g g' . g' P
    t6lo, t6hi = _scale(2.0, t6lo, t6hi)
    alo, ahi = _sub(t4lo, t4hi, t5lo, t5hi)
    alo, ahi = _add(alo, ahi, t6lo, t6hi)
    alo, ahi = _scale(1.0 / i1, alo, ahi)
    tlo, thi = _add(t1lo, t1hi, t2lo, t2hi)
    tlo, thi = _add(tlo, thi, t3lo, t3hi)
    fplo, fphi = _add(tlo, thi, alo, ahi)
    return klo, khi, -v1hi, -v1lo, flo, fhi, fplo, fphi, True


@njit(cache=True, inline="always")
def _mean_value_lo(base, dlo, dhi, sigma, w):
    """Lower bound of f on [x, x + sigma w] from f(x) >= base and f' in [dlo, dhi]."""
    dmin = dlo if sigma > 0.0 else -dhi
    if dmin >= 0.0:
        return base
    return base + dmin * w * (1.0 + _U) - abs(base) * _U - _TINY


@njit(cache=True, inline="always")
def _predicted(base, dlo, dhi, sigma, w):
    """The width the mean-value form would certify (w if it does)."""
    dmin = dlo if sigma > 0.0 else -dhi
    if dmin >= 0.0:
        return w
    return min(w, 0.9 * base / -dmin)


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
    The first trial width is the local scale min(x, pi - x) / 2; towards the pole a trial
    goes at most to 2 a_bar from it (a_bar: where the centrifugal barrier q^2/(2 I1) reaches
    E_red), and within 4 a_bar at most half way (q varies on the scale of the tilt there);
    certified: x = y and the width doubles (is kept if the last trial failed); not: it shrinks
    to the mean-value form's prediction, by a factor 2 to 16.
    """
    hyp = math.hypot(h, r)
    c_top, g_top = cs * h / hyp, hyp * (1.0 + 2.0 * _U)
    x = a0
    ex = tilt_end(x, cs, h, r, lz, b)
    kb, fb = 0.0, 0.0          # lower bounds at x: K, N >= 0 hold there (the start, or certified)
    w = 0.5 * min(x, math.pi - x)
    shrunk = False             # the last trial at this x failed: keep the width after a success
    # the centrifugal barrier: q^2/(2 I1) > E_red within a_bar = |L_z - c_s b| / sqrt(2 I1 E_red)
    # (roughly) of the pole
    a_bar = abs(lz - cs * b) / math.sqrt(2.0 * i1 * max(ered, 1e-300))
    for _ in range(max_iter):
        rem = abs(a_end - x)
        if rem == 0.0:
            return 0, a_end, a_end, 0.0, 0.0
        if cs * sigma < 0.0:                             # towards the pole: see the docstring
            d_pole = x if cs > 0.0 else math.pi - x
            w = min(w, max(0.5 * d_pole, d_pole - 2.0 * a_bar))
        if w >= rem:
            w, y = rem, a_end
        else:
            y = x + sigma * w
        w_act = abs(y - x) * (1.0 + _U)
        ey = tilt_end(y, cs, h, r, lz, b)
        if sigma > 0.0:
            klo, _, kplo, kphi, flo, _, fplo, fphi, dv = enclose(ex, ey, c_top, g_top, cs, h, r, i1, lz, b, ered, 1)
        else:
            klo, _, kplo, kphi, flo, _, fplo, fphi, dv = enclose(ey, ex, c_top, g_top, cs, h, r, i1, lz, b, ered, 1)
        k_ok = klo >= 0.0 or (dv and _mean_value_lo(kb, kplo, kphi, sigma, w_act) >= 0.0)
        f_ok = flo >= 0.0 or (dv and _mean_value_lo(fb, fplo, fphi, sigma, w_act) >= 0.0)
        if k_ok and f_ok:
            x, ex = y, ey
            kb, fb = _base(ex, c_top, g_top, cs, h, r, i1, lz, b, ered)
            if not shrunk:
                w *= 2.0
            shrunk = False
            continue
        k_dec = (-kphi if sigma > 0.0 else kplo) > 0.0      # sigma K' < 0 on the interval
        f_dec = (-fphi if sigma > 0.0 else fplo) > 0.0
        w_min = max(TOL_ROOT * min(x, math.pi - x), 4.0 * _U * abs(x))
        if (k_ok or k_dec) and (f_ok or f_dec) or w <= w_min:
            ky, ny, _, _, _, _, _ = tilt_terms(y, cs, h, r, i1, lz, b, ered)
            if ky < 0.0 or ny < 0.0:
                if w <= w_min or ((k_ok or ky < 0.0) and (f_ok or ny < 0.0)):
                    return 1, x, y, ky, ny
            elif w <= w_min:                                 # a tangency: step over it
                x, ex = y, ey
                kb, fb = _base(ex, c_top, g_top, cs, h, r, i1, lz, b, ered)
                shrunk = False
                continue
        w_new = 0.5 * w
        if not k_ok:
            w_new = min(w_new, _predicted(kb, kplo, kphi, sigma, w))
        if not f_ok:
            w_new = min(w_new, _predicted(fb, fplo, fphi, sigma, w))
        w = max(w_new, 0.0625 * w)
        shrunk = True
    return -1, x, x, 0.0, 0.0


@njit(cache=True, inline="always")
def _base(ex, c_top, g_top, cs, h, r, i1, lz, b, ered):
    """Lower bounds of K and F at x for the mean-value forms (>= 0: x is certified)."""
    klo, _, _, _, flo, _, _, _, _ = enclose(ex, ex, c_top, g_top, cs, h, r, i1, lz, b, ered, 0)
    return max(klo, 0.0), max(flo, 0.0)
