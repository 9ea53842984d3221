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

from collections.abc import Mapping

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

#: The rock values a variant may change (the rest are the template's).
VARIANT_NAMES = ("f_mat", "e0_min", "alpha", "e50_kj_kg", "strength_sd", "strength_size_exp",
                 "t10_max", "t10_rate_t_kwh", "fine_slope", "surface_rate_kg_kj",
                 "surface_size_ratio", "surface_slope")


def vsi_path(vsi: VSICrusher) -> bool:
    """Whether ``vsi`` takes the per-impact path with the rock's own t-family (what
    :func:`vsi_products` computes): ``progeny="t10"`` and no appearance override."""
    return vsi.appearance is None and vsi.rock.t10_progeny is not None


def t_family_powers(grid: SizeGrid, t10_max: NDArray[np.float64],
                    fine_slope: NDArray[np.float64]) -> NDArray[np.float64]:
    """``P[v, j, b, i] = exp(-b D g_ji)`` ``(k, n, T10_NODES, n)`` of ``k`` progeny models:
    ``1 - P`` at ``b = T10_NODES - 1 - a`` is the cumulative t-family of parent ``j`` at
    class ``i`` on node ``a`` of :func:`~vsikit.vsi.t_family_transfer.t_family_table`
    (``D`` its node spacing, ``g`` its exponent), to rounding; 0 where ``i`` is not finer
    than ``j`` (everything passes there). Built by repeated squaring: one exponential per
    ``(j, i)``, not per node.

    >>> from vsikit.breakage.progeny import T10Progeny
    >>> from vsikit.vsi.t_family_transfer import t_family_table
    >>> g = SizeGrid.default()
    >>> pw = t_family_powers(g, np.array([0.4]), np.array([0.8]))[0]
    >>> own = t_family_table(g, T10Progeny(0.4, 1.0, 0.8))[1].transpose(1, 0, 2)
    >>> finer = np.arange(16)[None, None, :] > np.arange(16)[:, None, None]
    >>> bool(np.max(np.abs(np.where(finer, 1.0 - pw[:, ::-1], 1.0) - own)) < 1e-14)
    True
    """
    n = grid.n_classes
    up = grid.upper_mm
    finer = np.arange(n)[None, :] > np.arange(n)[:, None]  # [j, i]: i finer than j
    base = np.where(finer, up[:, None] / np.where(finer, up[None, :], 1.0) - 1.0, 9.0) / 9.0
    g = base[None] ** (-np.asarray(fine_slope, dtype=float)[:, None, None])
    spacing = -np.log1p(-np.asarray(t10_max, dtype=float)) / (T10_NODES - 1)
    z = np.where(finer[None], np.exp(-spacing[:, None, None] * g), 0.0)
    out = np.empty((z.shape[0], n, T10_NODES, n))
    out[:, :, 0] = finer
    power, filled = z, 1
    while filled < T10_NODES:  # out[.., filled:2 filled] = out[.., :filled] z^filled
        count = min(filled, T10_NODES - filled)
        np.multiply(out[:, :, :count], power[:, :, None], out=out[:, :, filled:filled + count])
        filled += count
        power = power * power
    return out


def _column(values: Mapping[str, ArrayLike], rock: object, name: str, k: int
            ) -> NDArray[np.float64]:
    """The ``(k,)`` values of ``name``: the variants' own, else the template rock's."""
    v = values[name] if name in values else getattr(rock, name)
    return np.broadcast_to(np.asarray(v, dtype=float), (k,))


def _quantile_selection(template: VSICrusher, x_m: NDArray[np.float64],
                        e: NDArray[np.float64], col: Mapping[str, NDArray[np.float64]]
                        ) -> NDArray[np.float64]:
    """Each variant's one-impact selection per class and quantile ``(k, m, n, q)``."""
    rock = template.rock
    c = {n: v[:, None, None, None] for n, v in col.items()}
    if rock.selection == "lognormal":
        x_mm = x_m[None, None, :, None] * 1e3
        e50 = 1e3 * c["e50_kj_kg"] * (x_mm / X_REF_MM) ** (-c["strength_size_exp"])
        with np.errstate(divide="ignore"):
            z = np.log(np.maximum(e[None], 0.0) / e50) / c["strength_sd"]
        return normal_cdf(z)
    conv = rock.energy_convention
    return np.asarray(selection(x_m[None, None, :, None], e[None], c["f_mat"], c["e0_min"],
                                c["alpha"], size_unit_m=conv.size_unit_m,
                                energy_unit_j_kg=conv.energy_unit_j_kg))


def _body_breakage(grid: SizeGrid, e_prog: NDArray[np.float64], ws_p: NDArray[np.float64],
                   col: Mapping[str, NDArray[np.float64]]) -> NDArray[np.float64]:
    """``(k, m, n)``: the class fractions the body breakage sends to each class, given each
    quantile's broken mass ``ws_p`` ``(k, m, n, q)`` (share times the class's fraction) and
    the energies ``e_prog`` its ``t10`` follows (broadcasting against it).

    Each quantile's mass is spread onto the two nodes of ``ln(1 - t10)`` around its own
    (linear weights ``W``); the cumulative progeny passing class ``i``'s upper size is
    ``sum_j sum_a W_ja B_ja(i)`` with ``B = 1 - P`` (:func:`t_family_powers`), differenced
    down the sieves."""
    k, m, n, _ = ws_p.shape
    t10max = col["t10_max"][:, None, None, None]
    rate = col["t10_rate_t_kwh"][:, None, None, None]
    t10 = np.clip(t10max * -np.expm1(-rate * (np.maximum(e_prog, 0.0) / J_KG_PER_KWH_T)),
                  1e-9, 1 - 1e-9)
    n0 = np.log1p(-t10max)
    top = T10_NODES - 1
    pos = np.broadcast_to(np.clip((np.log1p(-t10) - n0) / (-n0 / top), 0.0, top), ws_p.shape)
    node = np.minimum(pos.astype(np.intp), top - 1)
    frac = pos - node
    # bins in [variant, tip speed, parent j, power b = top - node] order
    base = ((np.arange(k)[:, None, None, None] * m + np.arange(m)[None, :, None, None]) * n
            + np.arange(n)[None, None, :, None]) * T10_NODES + (top - node)
    size = k * m * n * T10_NODES
    w = (np.bincount(base.ravel(), (ws_p * (1.0 - frac)).ravel(), size)
         + np.bincount((base - 1).ravel(), (ws_p * frac).ravel(), size)
         ).reshape(k, m, n * T10_NODES)
    powers = t_family_powers(grid, col["t10_max"], col["fine_slope"])
    kept = np.matmul(w, powers.reshape(k, n * T10_NODES, n))  # what stays coarser than i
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
    ratio = surface_energy_ratio(grid, v)[None, :, :, None] if surface else None
    lognormal = rock.selection == "lognormal"
    factor = (x[None, :] * 1e3 / X_REF_MM) ** col["strength_size_exp"][:, None] \
        if lognormal else None
    b_surface = _surface_matrices(grid, col) if surface else None
    p = np.array(np.broadcast_to(np.asarray(feeds, dtype=float), (k, v.size, n)))
    for i in range(template.impacts):
        e = scaled_energies(energies, template.later_impact_energy_ratio**i)
        s_q = _quantile_selection(template, x, e, col)
        ws = weights[None] * s_q  # (k, m, n, q) broken share per quantile
        if factor is not None:  # the log-normal strength: t10 follows E / E50(x)
            e_prog = e[None] * factor[:, None, :, None]
        else:  # the energies themselves; one class's where every class meets the same
            e_prog = e[None, :, :1] if e.strides[1] == 0 else e[None]
        new = _body_breakage(grid, e_prog, ws * p[..., None], col)
        lost = ws.sum(axis=-1)
        if b_surface is not None and ratio is not None:
            rate = col["surface_rate_kg_kj"][:, None, None, None]
            loss = -np.expm1(-rate * (np.maximum(ratio * e[None], 0.0) / 1000.0))
            a = np.sum(weights[None] * (1.0 - s_q) * loss, axis=-1)
            a[..., -1] = 0.0  # the pan cannot get finer
            new += np.einsum("kij,kmj->kmi", b_surface, a * p)
            lost += a
        p = new + (1.0 - lost) * p
    return p


def _surface_matrices(grid: SizeGrid, col: Mapping[str, NDArray[np.float64]]
                      ) -> NDArray[np.float64]:
    """Each variant's surface-progeny breakage matrix ``(k, n, n)`` (one per distinct
    ``(surface_size_ratio, surface_slope)``; the rate does not shape the progeny)."""
    pairs = np.column_stack([col["surface_size_ratio"], col["surface_slope"]])
    keys, inv = np.unique(pairs, axis=0, return_inverse=True)
    mats = np.array([breakage_matrix(grid, SurfaceBreakage(0.0, float(r), float(s)))
                     for r, s in keys])
    return mats[inv.reshape(-1)]
