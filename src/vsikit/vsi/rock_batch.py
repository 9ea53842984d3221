"""Products of many machines that differ only in their rock's Eq. 1 parameters and cubic
appearance (Monte Carlo draws of a calibration), in one array expression.

:func:`products_of_machines` gives, for a list of :class:`~vsikit.vsi.crusher.VSICrusher`
on the same grid, feed and tip speeds, what each one's ``product_fractions`` gives. Where
they share the energy source, rotor, impacts and energy convention and each takes the
stream-wide progeny path (no per-impact t-family, no surface breakage, no
energy-dependent appearance), the energies are computed once and Eq. 1 is evaluated for
every machine at once (its ``f_mat``, ``E0_min`` and ``alpha`` as arrays); each machine
keeps its own breakage matrix and the blocked kernel's formula ``p' = p + (S p) M``. Any
other list is run machine by machine.

Examples
--------
>>> from vsikit.breakage import RockParameters
>>> from vsikit.psd import RosinRammler, SizeGrid
>>> g = SizeGrid.default()
>>> feed = RosinRammler(8.0, 1.3).to_psd(g).fractions
>>> vsis = [VSICrusher(0.255, 70.0, RockParameters(f, 15.45, 0.85)) for f in (0.5, 1.0, 2.0)]
>>> p = products_of_machines(vsis, g, feed, [60.0, 70.0])
>>> one = [v.product_fractions(g, feed, [60.0, 70.0]) for v in vsis]
>>> p.shape, bool(np.max(np.abs(p - np.array(one))) < 1e-15)
((3, 2, 16), True)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit.breakage.selection import selection
from vsikit.psd.grid import SizeGrid
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.t_family_transfer import scaled_energies


def _batchable(vsis: Sequence[VSICrusher]) -> bool:
    """Whether the machines differ in nothing but their rock's Eq. 1 and cubic values (and
    select by Eq. 1)."""
    first = vsis[0]
    for v in vsis:
        if not stream_path(v):
            return False
        if (v.energy_source != first.energy_source or v.rotor_radius_m != first.rotor_radius_m
                or v.impacts != first.impacts
                or v.later_impact_energy_ratio != first.later_impact_energy_ratio
                or v.rock.convention != first.rock.convention):
            return False
    return True


def stream_path(vsi: VSICrusher) -> bool:
    """Whether ``vsi`` takes the stream-wide progeny path with Eq. 1's selection: no
    per-impact t-family, no surface breakage, no energy-dependent appearance, no
    log-normal strength (what :func:`stream_products` and the batched path of
    :func:`products_of_machines` compute)."""
    app: Any = vsi.appearance_model
    return not (vsi.per_impact_progeny or hasattr(app, "at_energy")
                or vsi.rock.selection != "eq1")


def stream_products(template: VSICrusher, grid: SizeGrid, feeds: ArrayLike,
                    tip_speeds_m_s: ArrayLike, rock_values: Mapping[str, ArrayLike],
                    breakage_matrices: NDArray[np.float64]) -> NDArray[np.float64]:
    """Product class fractions ``(k, m, n)`` of ``k`` variants of ``template``: the feeds
    ``(m, n)`` (one per tip speed, m/s, or one ``(n,)`` shared) through the template with
    its rock's Eq. 1 values replaced by row ``j`` of ``rock_values`` (``f_mat``,
    ``e0_min``, ``alpha``: ``(k,)`` arrays, absent names keep the template's) and its
    breakage matrix by ``breakage_matrices[j]`` ``(k, n, n)``.

    Row ``j`` is what ``product_fractions`` of that machine gives (to rounding); the
    template must take the stream-wide path (:func:`stream_path`) and its energy source,
    rotor, impacts and energy convention are every variant's. Energies are computed once.

    >>> from vsikit.breakage import RockParameters
    >>> from vsikit.psd import RosinRammler, SizeGrid
    >>> g = SizeGrid.default()
    >>> feed = RosinRammler(8.0, 1.3).to_psd(g).fractions
    >>> vsi = VSICrusher(0.255, 70.0, RockParameters(1.0, 15.45, 0.85))
    >>> b = np.broadcast_to(vsi.breakage_matrix(g), (2, 16, 16))
    >>> p = stream_products(vsi, g, feed, [60.0, 70.0], {"f_mat": [0.5, 2.0]}, b)
    >>> one = VSICrusher(0.255, 70.0, RockParameters(2.0, 15.45, 0.85)).product_fractions(
    ...     g, feed, [60.0, 70.0])
    >>> p.shape, bool(np.max(np.abs(p[1] - one)) < 1e-15)
    ((2, 2, 16), True)
    """
    if not stream_path(template):
        raise ValueError("stream_products needs a machine on the stream-wide progeny path")
    v = np.atleast_1d(np.asarray(tip_speeds_m_s, dtype=float))
    f = np.broadcast_to(np.asarray(feeds, dtype=float), (v.size, grid.n_classes))
    big_b = np.asarray(breakage_matrices, dtype=float)
    k = big_b.shape[0]
    energies, weights = template.energy_source.class_energies(grid, v,
                                                              template.rotor_radius_m)
    rock = template.rock
    conv = rock.energy_convention
    col = {n: np.broadcast_to(np.asarray(rock_values.get(n, getattr(rock, n)), dtype=float),
                              (k,))[:, None, None, None] for n in ("f_mat", "e0_min", "alpha")}
    x = grid.representative_m[None, None, :, None]
    big_m = np.swapaxes(big_b, 1, 2) - np.eye(grid.n_classes)  # M = b^T - I per variant
    p = f[None]
    for i in range(template.impacts):
        e = scaled_energies(energies, template.later_impact_energy_ratio**i)
        s_q = selection(x, e[None], col["f_mat"], col["e0_min"], col["alpha"],
                        size_unit_m=conv.size_unit_m, energy_unit_j_kg=conv.energy_unit_j_kg)
        s = np.sum(weights[None] * s_q, axis=-1)  # (k, m, n)
        p = p + np.matmul(s * p, big_m)  # p' = p + (S p) M
    return np.asarray(np.broadcast_to(p, (k, v.size, grid.n_classes)))


def products_of_machines(vsis: Sequence[VSICrusher], grid: SizeGrid, feed_fractions: ArrayLike,
                         tip_speeds_m_s: ArrayLike) -> NDArray[np.float64]:
    """Product class fractions ``(machines, speeds, n)`` of one feed ``(n,)`` through each
    machine at each tip speed (m/s)."""
    v = np.atleast_1d(np.asarray(tip_speeds_m_s, dtype=float))
    f = np.asarray(feed_fractions, dtype=float)
    if not vsis:
        return np.empty((0, v.size, grid.n_classes))
    if len(vsis) == 1 or f.ndim != 1 or not _batchable(vsis):
        return np.array([m.product_fractions(grid, f, v) for m in vsis])
    first = vsis[0]
    if np.any(v < 0) or not np.all(np.isfinite(v)):
        return np.array([m.product_fractions(grid, f, v) for m in vsis])  # its error
    rock_values = {k: [getattr(m.rock, k) for m in vsis] for k in ("f_mat", "e0_min", "alpha")}
    return stream_products(first, grid, f, v, rock_values,
                           np.array([m.breakage_matrix(grid) for m in vsis]))
