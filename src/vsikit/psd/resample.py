"""Monotone resampling of cumulative passing onto a grid, and Pxx interpolation."""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.errors import InputError
from vsikit.psd.grid import SizeGrid


def pchip(x: ArrayLike, y: ArrayLike, x_new: ArrayLike) -> NDArray[np.float64]:
    """Monotone piecewise cubic Hermite interpolation (Fritsch-Carlson / PCHIP).

    The same curve as :class:`scipy.interpolate.PchipInterpolator` (interior slopes
    are weighted harmonic means of the neighbouring secants, zero where the data turn;
    end slopes from the one-sided three-point formula, limited to keep the shape),
    written in numpy so that importing this module stays cheap. ``x`` must be strictly
    increasing; ``x_new`` outside ``[x[0], x[-1]]`` is extrapolated with the end cubics.

    >>> pchip([0.0, 1.0, 2.0], [0.0, 0.5, 1.0], [0.5, 1.5]).tolist()
    [0.25, 0.75]
    >>> pchip([0.0, 1.0, 2.0], [0.0, 1.0, 1.0], [1.5]).tolist()  # flat: no overshoot
    [1.0]
    """
    xs = np.asarray(x, dtype=float)
    ys = np.asarray(y, dtype=float)
    t = np.asarray(x_new, dtype=float)
    h = np.diff(xs)
    m = np.diff(ys) / h
    d = np.empty_like(ys)
    if xs.size == 2:
        d[:] = m[0]
    else:
        w1 = 2.0 * h[1:] + h[:-1]
        w2 = h[1:] + 2.0 * h[:-1]
        turn = (np.sign(m[1:]) != np.sign(m[:-1])) | (m[1:] == 0.0) | (m[:-1] == 0.0)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            inner = (w1 + w2) / (w1 / m[:-1] + w2 / m[1:])
        d[1:-1] = np.where(turn, 0.0, inner)
        d[0] = _end_slope(h[0], h[1], m[0], m[1])
        d[-1] = _end_slope(h[-1], h[-2], m[-1], m[-2])
    k = np.clip(np.searchsorted(xs, t, side="right") - 1, 0, xs.size - 2)
    hk = h[k]
    s = (t - xs[k]) / hk
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * ys[k] + (s3 - 2 * s2 + s) * hk * d[k]
            + (-2 * s3 + 3 * s2) * ys[k + 1] + (s3 - s2) * hk * d[k + 1])


def _end_slope(h0: float, h1: float, m0: float, m1: float) -> float:
    """One-sided three-point end slope, kept monotone (zero or capped at 3 secants)."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    if np.sign(d) != np.sign(m0):
        return 0.0
    if np.sign(m0) != np.sign(m1) and abs(d) > abs(3.0 * m0):
        return 3.0 * m0
    return float(d)


class OversizeWarning(UserWarning):
    """The top measured sieve passes less than 100 %: the rest is kept as oversize."""


#: Most points of one measured curve: the rows a lab sheet may have (vsikit.sheets).
MAX_POINTS = 10_000


def validate_passing(
    sieves_mm: ArrayLike, passing_pct: ArrayLike, *, source: str | None = None,
    first_row: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Check a cumulative passing curve and return it as arrays (mm, %).

    Sieves must be positive, strictly increasing and unique; passing must lie in
    0 - 100 % and must not decrease with size; nothing may be NaN. A curve whose values all
    lie in 0 - 1 with some above 0 reads as fractions given for percent (it would put 99 %
    or more of the sample above the top sieve): refused. Errors name the source, the row
    (``first_row`` is the line of the first value) and the field.

    >>> validate_passing([1, 2], [40, 30])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: row 2, field 'passing_pct': passing decreases with size: ...
    >>> validate_passing([1, 2, 4], [0.2, 0.6, 1.0])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: row 3, field 'passing_pct': every passing value is at most 1 ...
    """
    s = np.asarray(sieves_mm, dtype=float)
    p = np.asarray(passing_pct, dtype=float)
    row0 = first_row if first_row is not None else 1

    def err(msg: str, i: int, field: str) -> InputError:
        return InputError(msg, file=source, row=row0 + i, field=field)

    if s.shape != p.shape or s.ndim != 1:
        raise InputError("sieves and passing must be two lists of the same length", file=source)
    if s.size > MAX_POINTS:
        raise InputError(f"{s.size} sieves, more than the {MAX_POINTS} a measured curve may "
                         "have (the rows of a lab sheet)", file=source, field="sieves_mm")
    if s.size < 2:
        raise InputError("a PSD needs at least two sieves", file=source, field="sieve_mm")
    for i in range(s.size):
        if not np.isfinite(s[i]):
            raise err("sieve size is missing or not a number (NaN)", i, "sieve_mm")
        if not np.isfinite(p[i]):
            raise err("passing is missing or not a number (NaN)", i, "passing_pct")
        if s[i] <= 0:
            raise err(f"sieve size must be positive, got {s[i]:g} mm", i, "sieve_mm")
        if p[i] < 0 or p[i] > 100:
            raise err(f"passing must lie in 0 - 100 %, got {p[i]:g} %", i, "passing_pct")
        if i > 0 and s[i] == s[i - 1]:
            raise err(f"duplicate sieve {s[i]:g} mm", i, "sieve_mm")
        if i > 0 and s[i] < s[i - 1]:
            raise err(f"sieves are not sorted: {s[i]:g} mm after {s[i - 1]:g} mm", i, "sieve_mm")
        if i > 0 and p[i] < p[i - 1]:
            raise err(
                f"passing decreases with size: {p[i]:g} % at {s[i]:g} mm after "
                f"{p[i - 1]:g} % at {s[i - 1]:g} mm", i, "passing_pct")
    if 0 < p[-1] <= 1.0:
        raise err(f"every passing value is at most 1 % (the top sieve {s[-1]:g} mm passes "
                  f"{p[-1]:g} %): these look like fractions; give percent passing (0 - 100), "
                  "i.e. the fractions times 100", s.size - 1, "passing_pct")
    return s, p


def resample_passing(
    sieves_mm: ArrayLike, passing_pct: ArrayLike, grid: SizeGrid, *, source: str | None = None,
) -> NDArray[np.float64]:
    """Cumulative fraction passing each grid sieve, from a measured curve on any sieves.

    Interpolation is PCHIP in log size (monotone, never overshooting the data).
    Below the smallest measured sieve the curve is extended as a power law
    (Gates-Gaudin-Schuhmann) through the two finest points. Above the top measured
    sieve passing is 100 %; if the top sieve passes less than 100 %, the rest is
    oversize, kept in the grid's next class up, and an :class:`OversizeWarning` says so.

    >>> g = SizeGrid((1.0, 2.0, 4.0, 8.0))
    >>> np.round(resample_passing([1, 2, 4], [10, 40, 100], g), 3).tolist()
    [0.1, 0.4, 1.0, 1.0]
    """
    s, p = validate_passing(sieves_mm, passing_pct, source=source)
    frac = p / 100.0
    xs = np.log(s)
    out = np.empty(grid.n_classes)
    gs = grid.sieves
    inside = (gs >= s[0]) & (gs <= s[-1])
    out[inside] = np.clip(pchip(xs, frac, np.log(gs[inside])), 0.0, 1.0)
    below = gs < s[0]
    if np.any(below):
        if frac[0] <= 0:
            out[below] = 0.0
        else:
            j = int(np.argmax(frac > frac[0])) if np.any(frac > frac[0]) else 0
            slope = (np.log(frac[j]) - np.log(frac[0])) / (xs[j] - xs[0]) if j > 0 else 1.0
            slope = max(slope, 0.3)
            out[below] = frac[0] * np.exp(slope * (np.log(gs[below]) - xs[0]))
    above = gs > s[-1]
    if frac[-1] < 1.0:
        where = f"{source}: " if source else ""
        if np.any(above):
            warnings.warn(
                f"{where}top sieve {s[-1]:g} mm passes {p[-1]:g} %: the remaining "
                f"{100 - p[-1]:.3g} % is oversize, kept in the class up to "
                f"{gs[above][0]:g} mm", OversizeWarning, stacklevel=2)
        else:
            warnings.warn(
                f"{where}top sieve {s[-1]:g} mm passes {p[-1]:g} % and the grid has no class "
                f"above it: the remaining {100 - p[-1]:.3g} % is put in the top class",
                OversizeWarning, stacklevel=2)
            out[-1] = 1.0
    out[above] = 1.0
    return np.maximum.accumulate(np.clip(out, 0.0, 1.0))


def pxx_mm(sieves_mm: ArrayLike, passing: ArrayLike, xx_pct: float) -> NDArray[np.float64]:
    """Size (mm) at which ``xx_pct`` % passes: log-linear between bracketing sieves.

    ``passing`` is the cumulative fraction (0 - 1) at increasing ``sieves_mm``, on its
    last axis, so batches work. Below the smallest sieve the curve is taken as linear
    from (0 mm, 0) to the smallest sieve. A value not reached by the top sieve is NaN.

    >>> float(pxx_mm([1, 2, 4], [0.2, 0.5, 1.0], 50))
    2.0
    >>> round(float(pxx_mm([1, 2, 4], [0.2, 0.5, 1.0], 75)), 4)
    2.8284
    """
    s = np.asarray(sieves_mm, dtype=float)
    P = np.asarray(passing, dtype=float)
    target = xx_pct / 100.0
    if P.ndim == 1:
        return _pxx_one(s, P, target)
    flat = P.reshape(-1, P.shape[-1])
    # first sieve index where passing >= target
    reached = flat >= target - 1e-12
    k = np.argmax(reached, axis=1)
    ok = reached.any(axis=1)
    rows = np.arange(flat.shape[0])
    p_hi = flat[rows, k]
    p_lo = np.where(k > 0, flat[rows, np.maximum(k - 1, 0)], 0.0)
    s_hi = s[k]
    s_lo = np.where(k > 0, s[np.maximum(k - 1, 0)], 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(p_hi > p_lo, (target - p_lo) / (p_hi - p_lo), 1.0)
        t = np.clip(t, 0.0, 1.0)
        log_interp = np.exp(np.log(np.where(s_lo > 0, s_lo, 1.0)) * (1 - t) + np.log(s_hi) * t)
    res = np.where(k > 0, log_interp, s_hi * t)
    res = np.where(ok, res, np.nan)
    return res.reshape(P.shape[:-1]) if P.ndim > 1 else res.reshape(())


def _pxx_one(s: NDArray[np.float64], P: NDArray[np.float64], target: float
             ) -> NDArray[np.float64]:
    """:func:`pxx_mm` of one curve: the same arithmetic on scalars (no batch arrays)."""
    reached = P >= target - 1e-12
    k = int(np.argmax(reached))
    if not reached[k]:
        return np.array(np.nan)
    p_hi, s_hi = P[k], s[k]
    p_lo, s_lo = (P[k - 1], s[k - 1]) if k > 0 else (0.0, 0.0)
    t = min(max((target - p_lo) / (p_hi - p_lo), 0.0), 1.0) if p_hi > p_lo else 1.0
    if k == 0:
        return np.array(s_hi * t)
    lo = np.log(s_lo) if s_lo > 0 else 0.0
    return np.array(np.exp(lo * (1 - t) + np.log(s_hi) * t))


def fraction_below(sieves_mm: ArrayLike, passing: ArrayLike, size_mm: float) -> NDArray[np.float64]:
    """Cumulative fraction below ``size_mm``: log-linear between sieves (inverse of Pxx).

    >>> round(float(fraction_below([1, 2, 4], [0.2, 0.5, 1.0], 2.8284271)), 4)
    0.75
    """
    s = np.asarray(sieves_mm, dtype=float)
    P = np.asarray(passing, dtype=float)
    if size_mm >= s[-1]:
        return P[..., -1].copy()
    if size_mm <= s[0]:
        return P[..., 0] * max(size_mm, 0.0) / s[0]
    k = int(np.searchsorted(s, size_mm, side="right"))
    log_lo = np.log(s[k - 1])
    t = (np.log(size_mm) - log_lo) / (np.log(s[k]) - log_lo)
    if P.ndim == 1:
        return P[k - 1] * (1 - t) + P[k] * t
    return P[..., k - 1] * (1 - t) + P[..., k] * t
