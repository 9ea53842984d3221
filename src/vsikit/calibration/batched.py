"""The calibration model for many parameter vectors at once.

A search asks for the residuals of many vectors ``z`` together: a forward-difference
Jacobian (the point and one step per parameter), the start candidates, the doubling
check's refits. :class:`BatchedModel` gives the simulated % passing of ``k`` vectors in
one array expression per group of cuts (same rotor, cascade and chamber mode): the
cuts' impact energies are the same for every vector and the selection (Eq. 1 or the
log-normal strength) is evaluated for all vectors at once. On the stream-wide progeny
path each vector keeps its own breakage matrix
(:func:`vsikit.vsi.rock_batch.stream_products`; the cubic's matrices are built stacked,
:func:`vsikit.breakage.matrix.stacked_breakage_matrices`, any other appearance once per
distinct value). The VSI model (appearance ``"vsi"``: the rock's own t-family per impact
energy quantile and class, and surface breakage) batches through
:func:`vsikit.vsi.progeny_batch.vsi_products`. The numbers are the vector-by-vector ones
to rounding (``tests/calibration/test_batched_model.py``,
``tests/calibration/test_batched_vsi.py``).

An energy-dependent stream appearance (``"t10e"``), a cascade or an anvil chamber have
:meth:`BatchedModel.build` return ``None``, and the problem evaluates such vectors one by
one. So does any model whose start vector the batched expression does not reproduce (to
:data:`SELF_CHECK_PCT`): a model the batched expressions do not know falls back to the
machines' own path instead of being computed wrongly. Nothing here names a fitted
parameter beyond what the model reads: the rock's values and the appearance's own
values, whichever of them the parameter space varies.

Examples
--------
>>> from vsikit.psd import RosinRammler
>>> from vsikit.breakage import RockParameters
>>> from vsikit.calibration import Calibrator, synthetic_cuts
>>> cuts = synthetic_cuts(RockParameters(0.4, 17.0, 0.88), RosinRammler(6.0, 1.2).to_psd(),
...                       [60.0, 80.0], noise_pct=0.0, seed=1)
>>> prob = Calibrator(selection="eq1", appearance="cubic").problem(cuts)
>>> zs = prob.space.start_z() + np.array([[0.0] * 5, [0.1, 0.0, 0.0, 0.0, 0.0]])
>>> many = prob.simulated_pct_many(zs)
>>> bool(np.max(np.abs(many[1] - prob.simulated_pct(zs[1]))) < 1e-10)
True
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.appearance import CubicAppearance
from vsikit.breakage.matrix import stacked_breakage_matrices
from vsikit.breakage.selection import selection
from vsikit.breakage.strength import lognormal_selection
from vsikit.calibration.parameters import CUBIC_NAMES, SELECTION_NAMES, STRENGTH_NAMES
from vsikit.psd.grid import SizeGrid
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.progeny_batch import VARIANT_NAMES, vsi_path, vsi_products
from vsikit.vsi.rock_batch import stream_path, stream_products

#: Vectors per array expression (bounds the temporaries: 64 x cuts x classes x energies).
CHUNK = 64
#: The batched start vector must give the problem's own % passing to this (%-points).
SELF_CHECK_PCT = 1e-9


@dataclass(frozen=True)
class _Group:
    """Cuts sharing a machine: their template crusher, row indices, feeds and speeds."""

    template: VSICrusher
    rows: tuple[int, ...]
    feeds: NDArray[np.float64]
    speeds: NDArray[np.float64]


class BatchedModel:
    """Simulated % passing ``(k, n_cuts, n_sieves)`` of ``k`` parameter vectors.

    Build it with :meth:`build` from a problem; ``None`` means the problem's model does
    not batch (see the module notes).
    """

    def __init__(self, prob: Any, groups: Sequence[_Group]) -> None:
        self.prob = prob
        self.grid: SizeGrid = prob.grid
        self.groups = tuple(groups)
        self._b: dict[tuple[float, ...], NDArray[np.float64]] = {}

    @classmethod
    def build(cls, prob: Any) -> BatchedModel | None:
        """The batched model of ``prob`` (a
        :class:`~vsikit.calibration.problem.CalibrationProblem`), or ``None``."""
        values = prob.space.values(prob.space.start_z())
        groups = []
        for r, chamber, idx, feeds, speeds in prob._groups:
            if not chamber.is_full_rotor_rock:
                return None
            template = prob.crusher(values, r)
            if not (vsi_path(template) or (stream_path(template)
                                            and template.appearance is not None)):
                return None
            groups.append(_Group(template, tuple(idx), feeds, speeds))
        model = cls(prob, groups)
        # a model this does not know (another selection model, a changed Eq. 1): the start
        # vector must give the problem's own numbers, else every vector goes one by one
        z0 = prob.space.start_z()
        own = prob.simulated_pct(z0)
        prob.n_evaluations -= 1  # the check is no evaluation of the search
        if not np.allclose(model.simulated_pct(z0[None, :])[0], own, rtol=0.0,
                           atol=SELF_CHECK_PCT):
            return None
        return model

    def _matrices(self, values: Mapping[str, NDArray[np.float64]], k: int
                  ) -> NDArray[np.float64]:
        """The breakage matrix ``(k, n, n)`` of each vector's appearance."""
        appearance = self.prob.appearance
        if appearance == "cubic":
            betas = np.column_stack([values[n] for n in CUBIC_NAMES])
            return stacked_breakage_matrices(
                self.grid, lambda xi: CubicAppearance.stacked_cumulative(betas, xi))
        names = sorted(n for n in values if n not in SELECTION_NAMES)
        radius = self.groups[0].template.rotor_radius_m
        out = np.empty((k, self.grid.n_classes, self.grid.n_classes))
        for j in range(k):  # another appearance: its model's own matrix, once per value
            key = tuple(float(values[n][j]) for n in names)
            if key not in self._b:
                vsi = self.prob.crusher({n: float(values[n][j]) for n in values}, radius)
                self._b[key] = vsi.breakage_matrix(self.grid)
            out[j] = self._b[key]
        return out

    def simulated_pct(self, zs: NDArray[np.float64]) -> NDArray[np.float64]:
        """Simulated cumulative % passing, ``(k, n_cuts, n_sieves)``, of the rows of ``zs``."""
        zs = np.atleast_2d(np.asarray(zs, dtype=float))
        out = np.empty((zs.shape[0], *self.prob.measured_pct.shape))
        for c0 in range(0, zs.shape[0], CHUNK):
            chunk = zs[c0:c0 + CHUNK]
            values = self.prob.space.values_many(chunk)
            for g in self.groups:
                frac = self.products(g.template, g.feeds, g.speeds, values)
                out[c0:c0 + chunk.shape[0], list(g.rows)] = 100.0 * self.grid.passing(frac)
        return out

    def products(self, template: VSICrusher, feeds: NDArray[np.float64],
                 speeds: NDArray[np.float64], values: Mapping[str, NDArray[np.float64]]
                 ) -> NDArray[np.float64]:
        """Product fractions ``(k, m, n)`` of the variants of ``template`` whose values
        (``(k,)`` arrays per name) are ``values``: the VSI model's per-impact path
        (:func:`~vsikit.vsi.progeny_batch.vsi_products`) or the stream-wide one."""
        if vsi_path(template):
            return vsi_products(template, self.grid, feeds, speeds,
                                {n: values[n] for n in VARIANT_NAMES if n in values})
        k = len(next(iter(values.values())))
        return stream_products(template, self.grid, feeds, speeds,
                               {n: values[n] for n in SELECTION_NAMES},
                               self._matrices(values, k))


def selections_of_draws(prob: Any, zs: NDArray[np.float64], cut: Any) -> NDArray[np.float64]:
    """First-impact selection ``(draws, n)`` of ``cut`` for each row of ``zs``: what
    ``prob.crusher(...).selections`` gives one draw at a time, for all draws in one array
    expression (the energies at the cut's speed are the same for every draw), under the
    problem's selection model (thesis Eq. 1 or the log-normal strength)."""
    values = prob.space.values_many(zs)
    vsi = prob.crusher(prob.space.values(zs[0]), cut.rotor_radius_m)
    conv = vsi.rock.energy_convention
    e, w = vsi.energy_source.class_energies(prob.grid, np.array([cut.tip_speed_m_s]),
                                            vsi.rotor_radius_m)
    x = prob.grid.representative_m[None, :, None]
    if prob.space.selection == "lognormal":
        col = {k: values[k][:, None, None] for k in STRENGTH_NAMES}
        s_q = lognormal_selection(x, e[0][None], col["e50_kj_kg"], col["strength_sd"],
                                  col["strength_size_exp"])
    else:
        col = {k: values[k][:, None, None] for k in SELECTION_NAMES}
        s_q = selection(x, e[0][None], col["f_mat"], col["e0_min"], col["alpha"],
                        size_unit_m=conv.size_unit_m, energy_unit_j_kg=conv.energy_unit_j_kg)
    np.multiply(s_q, w[0][None], out=s_q)  # in place: a thousand draws' array is large
    return np.asarray(s_q.sum(axis=-1))


def draw_products(prob: Any, drawn: Mapping[str, NDArray[np.float64]], rotor_radius_m: float,
                  feed_fractions: NDArray[np.float64], speeds: NDArray[np.float64]
                  ) -> NDArray[np.float64] | None:
    """Product fractions ``(draws, speeds, n)`` of a fit's posterior draws (natural values
    of the varied parameters, one array per name, the rest at the fit's values in
    ``prob.space``) for one feed at ``speeds`` (m/s) through the rotor of
    ``rotor_radius_m``, in one array expression; ``None`` where the model does not batch
    (:class:`BatchedModel`), for the caller to build the machines."""
    model = prob._batched
    if model is None:
        model = prob._batched = BatchedModel.build(prob) or False
    if model is False:
        return None
    k = len(next(iter(drawn.values())))
    values = {n: np.full(k, float(v)) for n, v in prob.space.fixed.items()}
    values.update({n: np.asarray(v, dtype=float) for n, v in drawn.items()})
    if prob.space.beta_sum_one:
        values["beta4"] = 1.0 - values["beta1"] - values["beta2"] - values["beta3"]
    template = prob.crusher(prob.space.values(prob.space.start_z()), rotor_radius_m)
    return model.products(template, np.asarray(feed_fractions, dtype=float),
                          np.asarray(speeds, dtype=float), values)
