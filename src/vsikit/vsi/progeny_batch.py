"""Products of many VSI-model variants (the rock's own t-family per impact and surface
breakage) in one array expression: a calibration's vectors of the ``"vsi"`` appearance.

:func:`vsi_products` gives, for ``k`` variants of a template machine that takes the
per-impact path (:func:`vsi_path`: the rock's ``progeny="t10"``, no appearance override),
what each variant's ``product_fractions`` gives (to rounding). The variants differ in
their rock's values only: the selection's (thesis Eq. 1's ``f_mat``, ``e0_min``,
``alpha``, or the log-normal strength's ``e50_kj_kg``, ``strength_sd``,
``strength_size_exp``), the t-family's (``t10_max``, ``t10_rate_t_kwh``,
``fine_slope``) and the surface breakage's (``surface_rate_kg_kj``,
``surface_size_ratio``, ``surface_slope``). The energy quantiles per class are computed
once; every variant's selection per quantile, ``t10`` per quantile and surface loss are
one array expression each, and each quantile's broken share is spread onto the two
nodes of its variant's t-family table around its ``ln(1 - t10)``, as
:func:`vsikit.vsi.t_family_transfer.t_family_transfer` does (the tables' powers built by
repeated squaring: :func:`t_family_powers`). Energies in J/kg, sizes in m.

Examples
--------
>>> from vsikit.breakage import RockParameters
>>> from vsikit.breakage.params import VSI_DEFAULTS
>>> from vsikit.psd import RosinRammler, SizeGrid
>>> g = SizeGrid.default()
>>> feed = RosinRammler(8.0, 1.3).to_psd(g).fractions
>>> vsi = VSICrusher(0.255, 70.0, RockParameters(1.0, 15.45, 0.85, **{
...     **VSI_DEFAULTS, "surface_rate_kg_kj": 0.01}))
>>> p = vsi_products(vsi, g, feed, [60.0, 70.0], {"fine_slope": np.array([0.6, 0.9])})
>>> one = VSICrusher(0.255, 70.0, vsi.rock.with_values(fine_slope=0.9))
>>> p.shape, bool(np.max(np.abs(p[1] - one.product_fractions(g, feed, [60.0, 70.0]))) < 1e-13)
((2, 2, 16), True)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.breakage.matrix import breakage_matrix
from vsikit.breakage.normal_cdf import normal_cdf
from vsikit.breakage.progeny import J_KG_PER_KWH_T, SurfaceBreakage
from vsikit.breakage.selection import selection
from vsikit.breakage.strength import X_REF_MM
from vsikit.psd.grid import SizeGrid
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.energy import surface_energy_ratio
from vsikit.vsi.t_family_transfer import T10_NODES, scaled_energies

#: The rock values a variant may change (the rest are the template's): Eq. 1's, the
#: log-normal strength's, the t-family's and the surface breakage's.
EQ1_NAMES = ("f_mat", "e0_min", "alpha")
STRENGTH_NAMES = ("e50_kj_kg", "strength_sd", "strength_size_exp")
VARIANT_NAMES = (*EQ1_NAMES, *STRENGTH_NAMES, "t10_max", "t10_rate_t_kwh", "fine_slope",
                 "surface_rate_kg_kj", "surface_size_ratio", "surface_slope")


def vsi_path(vsi: VSICrusher) -> bool:
    """Whether ``vsi`` takes the per-impact path with the rock's own t-family (what
    :func:`vsi_products` computes): ``progeny="t10"`` and no appearance override."""
    return vsi.appearance is None and vsi.rock.t10_progeny is not None


def finer_pairs(n: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Parent ``j`` and class ``i`` of every pair with ``i`` finer than ``j``, ordered by
    parent (each parent's classes one run): ``n (n - 1) / 2`` pairs.

    >>> [a.tolist() for a in finer_pairs(3)]
    [[0, 0, 1], [1, 2, 2]]
    """
    j, i = np.nonzero(np.arange(n)[None, :] > np.arange(n)[:, None])
    return j, i


def t_family_powers(grid: SizeGrid, t10_max: NDArray[np.float64],
                    fine_slope: NDArray[np.float64]) -> NDArray[np.float64]:
    """``P[v, b, p] = exp(-b D g_p)`` ``(k, T10_NODES, n (n - 1) / 2)`` of ``k`` progeny
    models on the :func:`finer_pairs` ``p = (j, i)``: ``1 - P`` at
    ``b = T10_NODES - 1 - a`` is the cumulative t-family of parent ``j`` at class ``i`` on
    node ``a`` of :func:`~vsikit.vsi.t_family_transfer.t_family_table` (``D`` its node
    spacing, ``g`` its exponent), to rounding. Built by repeated squaring: one exponential
    per pair, not per node.

    >>> from vsikit.breakage.progeny import T10Progeny
    >>> from vsikit.vsi.t_family_transfer import t_family_table
    >>> g = SizeGrid.default()
    >>> pw = t_family_powers(g, np.array([0.4]), np.array([0.8]))[0]
    >>> j, i = finer_pairs(16)
    >>> own = t_family_table(g, T10Progeny(0.4, 1.0, 0.8))[1][::-1][:, j, i]
    >>> bool(np.max(np.abs(1.0 - pw - own)) < 1e-14)
    True
    """
    j, i = finer_pairs(grid.n_classes)
    up = grid.upper_mm
    base = (up[j] / up[i] - 1.0) / 9.0
    g = base[None, :] ** (-np.asarray(fine_slope, dtype=float)[:, None])
    spacing = -np.log1p(-np.asarray(t10_max, dtype=float)) / (T10_NODES - 1)
    z = np.exp(-spacing[:, None] * g)
    out = np.empty((z.shape[0], T10_NODES, j.size))
    out[:, 0] = 1.0
    power, filled = z, 1
    while filled < T10_NODES:  # out[:, filled:2 filled] = out[:, :filled] z^filled
        count = min(filled, T10_NODES - filled)
        np.multiply(out[:, :count], power[:, None], out=out[:, filled:filled + count])
        filled += count
        power = power * power
    return out


def _column(values: Mapping[str, ArrayLike], rock: object, name: str, k: int
            ) -> NDArray[np.float64]:
    """The ``(k,)`` values of ``name``: the variants' own, else the template rock's."""
    v = values[name] if name in values else getattr(rock, name)
    return np.broadcast_to(np.asarray(v, dtype=float), (k,))


def _distinct(col: Mapping[str, NDArray[np.float64]], names: tuple[str, ...],
              fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args, col)`` of the variants, evaluated once per distinct combination of the
    values of ``names`` (all ``fn`` reads of ``col``) and spread back to every variant
    (axis 0 of each array it returns): a Jacobian's steps in one parameter share the
    rest's expressions."""
    rows: dict[tuple[float, ...], int] = {}
    inv = np.array([rows.setdefault(r, len(rows))
                    for r in zip(*(col[n].tolist() for n in names), strict=True)])
    if len(rows) == inv.size:
        return fn(*args, col)  # every variant its own
    first = np.zeros(len(rows), dtype=np.intp)
    first[inv[::-1]] = np.arange(inv.size)[::-1]  # each distinct row's first variant
    out = fn(*args, {n: v[first] for n, v in col.items()})
    return tuple(a[inv] for a in out) if isinstance(out, tuple) else out[inv]


def _quantile_selection(template: VSICrusher, x_m: NDArray[np.float64],
                        e: NDArray[np.float64], col: Mapping[str, NDArray[np.float64]]
                        ) -> NDArray[np.float64]:
    """Each variant's one-impact selection per class and quantile ``(k, m, n, q)``."""
    rock = template.rock
    if rock.selection == "lognormal":  # Phi(ln(E / E50(x)) / sigma), ln E shared
        e_row = e[:, :1] if e.strides[1] == 0 else e
        with np.errstate(divide="ignore"):
            ln_e = np.log(np.maximum(e_row, 0.0))
        ln_e50 = np.log(1e3 * col["e50_kj_kg"])[:, None] - col["strength_size_exp"][:, None] \
            * np.log(x_m * 1e3 / X_REF_MM)[None, :]
        z = ln_e[None] - ln_e50[:, None, :, None]
        z /= col["strength_sd"][:, None, None, None]
        return normal_cdf(z)
    c = {n: col[n][:, None, None, None] for n in ("f_mat", "e0_min", "alpha")}
    conv = rock.energy_convention
    return np.asarray(selection(x_m[None, None, :, None], e[None], c["f_mat"], c["e0_min"],
                                c["alpha"], size_unit_m=conv.size_unit_m,
                                energy_unit_j_kg=conv.energy_unit_j_kg))


def _t10_positions(x_m: NDArray[np.float64], lognormal: bool, e: NDArray[np.float64],
                   col: Mapping[str, NDArray[np.float64]]
                   ) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Each quantile's node ``a`` of its variant's ``ln(1 - t10)`` table below its own
    value and its linear weight on node ``a + 1``, as
    :func:`~vsikit.vsi.t_family_transfer.t_family_transfer` places them. The t-family
    follows ``E (x / x_ref)^phi`` under the log-normal strength (``E / E50(x)`` fixes
    ``t10``), else the impact energy ``E`` (one class's where every class meets the
    same energies)."""
    if lognormal:
        factor = (x_m[None, :] * 1e3 / X_REF_MM) ** col["strength_size_exp"][:, None]
        e_prog = e[None] * factor[:, None, :, None]
    else:
        e_prog = e[None, :, :1] if e.strides[1] == 0 else e[None]
    t10max = col["t10_max"][:, None, None, None]
    rate = col["t10_rate_t_kwh"][:, None, None, None]
    # exp and log, not expm1 and log1p (twice as fast): ln(1 - t10) to 1e-16 absolute,
    # what places a quantile between the nodes (their spacing is 1e-3 or more)
    a = np.maximum(e_prog, 0.0) * (-rate / J_KG_PER_KWH_T)  # in place from here
    np.exp(a, out=a)
    a -= 1.0
    a *= -t10max  # t10 = t10_max (1 - exp(-b E))
    np.clip(a, 1e-9, 1 - 1e-9, out=a)
    np.subtract(1.0, a, out=a)
    np.log(a, out=a)  # ln(1 - t10)
    n0 = np.log1p(-t10max)
    top = T10_NODES - 1
    a -= n0
    a *= top / -n0
    np.clip(a, 0.0, top, out=a)  # the position among the nodes
    node = a.astype(np.intp)
    np.minimum(node, top - 1, out=node)
    a -= node
    return node, a


def _surface_loss(e_s_kj_kg: NDArray[np.float64], col: Mapping[str, NDArray[np.float64]]
                  ) -> NDArray[np.float64]:
    """``a = 1 - exp(-k E_s)`` ``(k, m, n, q)``: the mass share each variant's surviving
    particles lose at the contact energies ``e_s_kj_kg`` ``(m, n, q)`` (kJ/kg)."""
    a = np.exp(-col["surface_rate_kg_kj"][:, None, None, None] * e_s_kj_kg[None])
    np.subtract(1.0, a, out=a)  # 1 - exp, not -expm1: 1e-16 of the class's mass
    return a


def _body_breakage(grid: SizeGrid, node: NDArray[np.intp], frac: NDArray[np.float64],
                   ws_p: NDArray[np.float64], col: Mapping[str, NDArray[np.float64]]
                   ) -> NDArray[np.float64]:
    """``(k, m, n)``: the class fractions the body breakage sends to each class, given each
    quantile's broken mass ``ws_p`` ``(k, m, n, q)`` (share times the class's fraction) and
    its place in the t-family table (:func:`_t10_positions`, broadcasting against it).

    Each quantile's mass is spread onto the two nodes of ``ln(1 - t10)`` around its own
    (linear weights ``W``); the cumulative progeny passing class ``i``'s upper size is
    ``sum_j sum_a W_ja B_ja(i)`` with ``B = 1 - P`` (:func:`t_family_powers`), differenced
    down the sieves."""
    k, m, n, _ = ws_p.shape
    top = T10_NODES - 1
    # bins in [parent j, variant, tip speed, power b = top - node] order
    base = ((np.arange(n)[None, None, :, None] * k + np.arange(k)[:, None, None, None]) * m
            + np.arange(m)[None, :, None, None]) * T10_NODES + (top - node)
    size = k * m * n * T10_NODES
    w = (np.bincount(base.ravel(), (ws_p * (1.0 - frac)).ravel(), size)
         + np.bincount((base - 1).ravel(), (ws_p * frac).ravel(), size)
         ).reshape(n, k, m, T10_NODES)
    powers = t_family_powers(grid, col["t10_max"], col["fine_slope"])
    kept = np.zeros((k, m, n))  # what stays coarser than each class's upper size
    first = 0
    for j in range(n - 1):  # parent j's finer classes are pairs first .. first + n - j - 2
        stop = first + n - j - 1
        kept[:, :, j + 1:] += np.matmul(w[j], powers[:, :, first:stop])
        first = stop
    cum = ws_p.sum(axis=(2, 3))[:, :, None] - kept
    out = cum.copy()
    out[..., :-1] -= cum[..., 1:]  # the pan keeps what passes its upper bound
    return out


def vsi_products(template: VSICrusher, grid: SizeGrid, feeds: ArrayLike,
                 tip_speeds_m_s: ArrayLike, rock_values: Mapping[str, ArrayLike]
                 ) -> NDArray[np.float64]:
    """Product class fractions ``(k, m, n)`` of ``k`` variants of ``template`` (which must
    take :func:`vsi_path`): the feeds ``(m, n)`` (one per tip speed, m/s, or one ``(n,)``
    shared), each variant's rock with the values of row ``j`` of ``rock_values`` (names of
    :data:`VARIANT_NAMES`, ``(k,)`` arrays; absent names keep the template's).

    Row ``j`` is what ``product_fractions`` of that machine gives, to rounding.
    """
    if not vsi_path(template):
        raise ValueError("vsi_products needs a machine with the rock's own t-family progeny")
    v = np.atleast_1d(np.asarray(tip_speeds_m_s, dtype=float))
    n = grid.n_classes
    k = max((np.size(a) for a in rock_values.values()), default=1)
    rock = template.rock
    col = {name: _column(rock_values, rock, name, k) for name in VARIANT_NAMES}
    energies, weights = template.energy_source.class_energies(grid, v, template.rotor_radius_m)
    x = grid.representative_m
    surface = template.surface_breakage
    ratio = surface_energy_ratio(grid, v)[:, :, None] if surface else None
    lognormal = rock.selection == "lognormal"
    names = STRENGTH_NAMES if lognormal else EQ1_NAMES
    prog = ("t10_max", "t10_rate_t_kwh", *(("strength_size_exp",) if lognormal else ()))

    p = np.array(np.broadcast_to(np.asarray(feeds, dtype=float), (k, v.size, n)))
    for i in range(template.impacts):
        e = scaled_energies(energies, template.later_impact_energy_ratio**i)
        s_q = _distinct(col, names, _quantile_selection, template, x, e)
        ws = weights[None] * s_q  # (k, m, n, q) broken share per quantile
        node, frac = _distinct(col, prog, _t10_positions, x, lognormal, e)
        new = _body_breakage(grid, node, frac, ws * p[..., None], col)
        lost = ws.sum(axis=-1)
        if ratio is not None:  # the unbroken share 1 - S loses a(r E) to surface progeny
            e_s = np.maximum(ratio * e, 0.0) / 1000.0  # kJ/kg, every variant's
            loss = _distinct(col, ("surface_rate_kg_kj",), _surface_loss, e_s)
            a = np.sum(weights[None] * (1.0 - s_q) * loss, axis=-1)
            a[..., -1] = 0.0  # the pan cannot get finer
            new += _surface_progeny(grid, col, a * p)
            lost += a
        p = new + (1.0 - lost) * p
    return p


def _surface_progeny(grid: SizeGrid, col: Mapping[str, NDArray[np.float64]],
                     lost: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(k, m, n)``: where the surface loss ``lost`` ``(k, m, n)`` of each class reports,
    through each variant's surface-progeny breakage matrix (one per distinct
    ``(surface_size_ratio, surface_slope)``; the rate does not shape the progeny)."""
    keys: dict[tuple[float, float], list[int]] = {}
    for j, key in enumerate(zip(col["surface_size_ratio"].tolist(),
                                col["surface_slope"].tolist(), strict=True)):
        keys.setdefault(key, []).append(j)
    if len(keys) == 1:
        return np.matmul(lost, _surface_matrix(grid, *next(iter(keys))).T)
    out = np.empty_like(lost)
    for key, rows in keys.items():
        out[rows] = np.matmul(lost[rows], _surface_matrix(grid, *key).T)
    return out


@lru_cache(maxsize=256)
def _surface_matrix(grid: SizeGrid, size_ratio: float, slope: float) -> NDArray[np.float64]:
    """The breakage matrix of the surface progeny ``(size_ratio, slope)`` on ``grid``."""
    return breakage_matrix(grid, SurfaceBreakage(0.0, size_ratio, slope))
