"""The calibratable parameters: names, documented defaults, bounds and the fitting transform.

The fit works in a transformed space ``z``: ``f_mat`` and ``E0_min`` are positive scale
parameters and are fitted as ``log(value)``; the others (``alpha``, the cubic's
``beta1..beta4``, the t10 model's ``t10`` and ``t10_shape``) are fitted as they are.
Bounds are given in natural units and mapped to ``z``.

Defaults (the values held when a parameter is not varied or cannot be identified) are
the medians of the thesis's Table 3 for ``f_mat``, ``E0_min`` and ``alpha``, and
vsikit's default cubic ``beta`` (``DEFAULT_BETA``).

Examples
--------
>>> d = default_values()
>>> d["f_mat"], d["e0_min"], d["alpha"]
(1.36, 19.39, 0.91)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from statistics import median

import numpy as np
from numpy.typing import NDArray

from vsikit.breakage.appearance import DEFAULT_BETA
from vsikit.breakage.params import VSI_DEFAULTS, thesis_table3
from vsikit.breakage.uncertainty import LOG_NAMES
from vsikit.errors import InputError

#: Parameters of the selection function (thesis Eq. 1 with vsikit's threshold reading).
SELECTION_NAMES = ("f_mat", "e0_min", "alpha")
#: Parameters of the log-normal strength per size (``selection="lognormal"``): the median
#: one-impact breakage energy of 10 mm (kJ/kg), the log spread of strengths and the size
#: exponent of the median (:mod:`vsikit.breakage.strength`).
STRENGTH_NAMES = ("e50_kj_kg", "strength_sd", "strength_size_exp")
#: The selection models the calibrator fits, and their parameters.
SELECTION_MODEL_NAMES = {"eq1": SELECTION_NAMES, "lognormal": STRENGTH_NAMES}
#: Parameters of the cubic appearance function (thesis Eq. 2).
CUBIC_NAMES = ("beta1", "beta2", "beta3", "beta4")
#: Parameters of the JK t10 appearance family.
T10_NAMES = ("t10", "t10_shape")
#: Parameters of the energy-dependent t10 family (t10 = t10_max (1 - exp(-t10_rate E))).
T10E_NAMES = ("t10_max", "t10_rate", "t10_shape")
#: The rock's own VSI breakage model (:class:`~vsikit.breakage.RockParameters` fields): the
#: JK t-family per impact energy (t10 = t10_max (1 - exp(-t10_rate_t_kwh E)) of each
#: impact, fine end ``fine_slope``) and surface breakage of the particles that do not
#: break in body (``surface_rate_kg_kj`` per kJ/kg of rock-on-rock contact energy).
VSI_NAMES = ("t10_max", "t10_rate_t_kwh", "fine_slope", "surface_rate_kg_kj",
             "surface_size_ratio", "surface_slope")
#: Appearance models the calibrator can fit, and their parameters.
APPEARANCE_NAMES = {"cubic": CUBIC_NAMES, "t10": T10_NAMES, "t10e": T10E_NAMES,
                    "vsi": VSI_NAMES}

#: Fitted in log space (positive scale parameters); the same set a stored uncertainty draws
#: in log space (:data:`vsikit.breakage.uncertainty.LOG_NAMES`).
LOG_PARAMS = LOG_NAMES

#: Default bounds in natural units: wide enough for every Table 3 row and well beyond.
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "f_mat": (0.005, 20.0),
    "e0_min": (1.0, 200.0),
    "alpha": (0.5, 1.5),
    "beta1": (0.0, 0.5),
    "beta2": (-1.0, 4.0),
    "beta3": (-6.0, 6.0),
    "beta4": (-4.0, 4.0),
    "t10": (0.01, 0.95),
    "t10_shape": (0.2, 3.0),
    "t10_max": (0.05, 0.95),
    "t10_rate": (0.05, 20.0),
    "t10_rate_t_kwh": (0.05, 20.0),
    "fine_slope": (0.1, 2.0),
    "surface_rate_kg_kj": (1e-4, 0.5),
    "surface_size_ratio": (0.02, 1.0),
    "surface_slope": (0.1, 2.0),
    "e50_kj_kg": (0.02, 50.0),
    "strength_sd": (0.05, 2.0),
    "strength_size_exp": (-0.5, 1.5),
}

#: Varied by default: the selection parameters and beta2, beta3. beta1 (the share of
#: progeny of vanishing size) is held at 0, and beta4 = 1 - beta1 - beta2 - beta3 so that
#: B(1) = 1 (no progeny above its parent). Add "beta1" to vary it, and pass
#: ``beta_sum_one=False`` to vary beta4 freely, as thesis Eq. 3 allows.
DEFAULT_VARY_CUBIC = ("f_mat", "e0_min", "alpha", "beta2", "beta3")
DEFAULT_VARY_T10 = ("f_mat", "e0_min", "alpha", "t10", "t10_shape")
DEFAULT_VARY_T10E = ("f_mat", "e0_min", "alpha", "t10_max", "t10_rate")
DEFAULT_VARY_VSI = ("f_mat", "e0_min", "alpha", "t10_max", "t10_rate_t_kwh", "fine_slope",
                    "surface_rate_kg_kj")


def default_values() -> dict[str, float]:
    """Documented defaults: Table 3 medians for f_mat, E0_min, alpha; default beta and t10."""
    return dict(_defaults())


@lru_cache(maxsize=1)
def _defaults() -> dict[str, float]:
    """:func:`default_values`, computed once (``statistics.median``: numpy's would import
    ``numpy.ma`` for its NaN check)."""
    rows = [r.params for r in thesis_table3()]
    out = {
        "f_mat": float(median([p.f_mat for p in rows])),
        "e0_min": float(median([p.e0_min for p in rows])),
        "alpha": float(median([p.alpha for p in rows])),
    }
    out.update({f"beta{i + 1}": float(b) for i, b in enumerate(DEFAULT_BETA)})
    out.update({"t10": 0.2, "t10_shape": 0.8, "t10_max": 0.45, "t10_rate": 1.0})
    out.update({k: float(VSI_DEFAULTS[k]) for k in VSI_NAMES  # type: ignore[arg-type]
                if k != "t10_max"})
    out.update({k: float(VSI_DEFAULTS[k]) for k in STRENGTH_NAMES})  # type: ignore[arg-type]
    return out


def default_vary(names: Sequence[str], selection: str) -> tuple[str, ...]:
    """A default list of varied parameters with Eq. 1's three replaced by the selection
    model's (the same list under ``"eq1"``).

    >>> default_vary(DEFAULT_VARY_CUBIC, "lognormal")[:4]
    ('e50_kj_kg', 'strength_sd', 'strength_size_exp', 'beta2')
    """
    own = SELECTION_MODEL_NAMES[check_selection(selection)]
    return own + tuple(n for n in names if n not in SELECTION_NAMES)


def check_selection(selection: str) -> str:
    """The selection model's key (any case), or an error naming the choices."""
    selection = str(selection).strip().lower()
    if selection not in SELECTION_MODEL_NAMES:
        raise InputError(f"unknown selection model {selection!r}; use "
                         f"{', '.join(SELECTION_MODEL_NAMES)}", field="selection")
    return selection


def check_appearance(appearance: str) -> str:
    """The appearance (progeny) model's name, or an error naming the choices.

    >>> check_appearance("vsi")
    'vsi'
    >>> check_appearance("jk")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'appearance': unknown appearance 'jk'; use cubic, t10, ...
    """
    if appearance not in APPEARANCE_NAMES:
        raise InputError(f"unknown appearance {appearance!r}; use "
                         f"{', '.join(APPEARANCE_NAMES)}", field="appearance")
    return appearance


@dataclass(frozen=True)
class ParameterSpace:
    """Which parameters vary, their bounds, and the map between natural and fitted values.

    Parameters
    ----------
    names:
        The varied parameters, in order.
    bounds:
        Natural-unit bounds per varied parameter.
    fixed:
        Values of every parameter (the varied ones' entries are starting values).

    Examples
    --------
    >>> sp = ParameterSpace.build(["f_mat", "alpha"], "cubic")
    >>> z = sp.to_z({"f_mat": 1.0, "alpha": 0.9})
    >>> [round(float(v), 3) for v in z]
    [0.0, 0.9]
    >>> round(sp.values(z)["f_mat"], 3)
    1.0
    """

    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]
    fixed: Mapping[str, float]
    beta_sum_one: bool = False
    selection: str = "eq1"

    @classmethod
    def build(cls, vary: Sequence[str], appearance: str,
              bounds: Mapping[str, tuple[float, float]] | None = None,
              start: Mapping[str, float] | None = None,
              beta_sum_one: bool = True, selection: str = "eq1") -> ParameterSpace:
        """Check the names against the selection and appearance models and fill defaults.

        With ``beta_sum_one`` (cubic only) beta4 is not fitted but follows as
        ``1 - beta1 - beta2 - beta3``, so the progeny curve reaches 1 at the parent size.
        """
        check_appearance(appearance)
        allowed = SELECTION_MODEL_NAMES[check_selection(selection)] + \
            APPEARANCE_NAMES[appearance]
        names = tuple(dict.fromkeys(vary))
        tie = beta_sum_one and appearance == "cubic"
        for n in names:
            if n not in allowed:
                raise InputError(f"cannot vary {n!r} with the {appearance} appearance and "
                                 f"the {selection} selection; choose from "
                                 f"{', '.join(allowed)}", field="vary")
            if tie and n == "beta4":
                raise InputError("beta4 follows from beta1..beta3 (beta_sum_one=True); vary "
                                 "beta1..beta3, or set beta_sum_one=False", field="vary")
        given = dict(bounds or {})
        for n in given:
            if n not in allowed:
                raise InputError(f"bounds for unknown parameter {n!r}", field="bounds")
        b = []
        for n in names:
            lo, hi = (float(v) for v in given.get(n, DEFAULT_BOUNDS[n]))
            if not lo < hi or (n in LOG_PARAMS and lo <= 0):
                raise InputError(f"bounds of {n} must satisfy 0 < low < high for log "
                                 f"parameters and low < high otherwise, got ({lo}, {hi})",
                                 field="bounds")
            b.append((lo, hi))
        values = default_values()
        values.update({k: float(v) for k, v in (start or {}).items()})
        for n, (lo, hi) in zip(names, b, strict=True):
            values[n] = float(np.clip(values[n], lo, hi))
        if tie:
            values["beta4"] = 1.0 - values["beta1"] - values["beta2"] - values["beta3"]
        return cls(names, tuple(b), values, tie, selection)

    @staticmethod
    def _fwd(name: str, v: float) -> float:
        return float(np.log(v)) if name in LOG_PARAMS else float(v)

    @staticmethod
    def _inv(name: str, z: float) -> float:
        return float(np.exp(z)) if name in LOG_PARAMS else float(z)

    @property
    def z_bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Lower and upper bounds in the fitted space."""
        lo = np.array([self._fwd(n, b[0]) for n, b in zip(self.names, self.bounds, strict=True)])
        hi = np.array([self._fwd(n, b[1]) for n, b in zip(self.names, self.bounds, strict=True)])
        return lo, hi

    def to_z(self, values: Mapping[str, float]) -> NDArray[np.float64]:
        """Natural values (of the varied parameters) to the fitted space."""
        return np.array([self._fwd(n, values[n]) for n in self.names])

    def start_z(self) -> NDArray[np.float64]:
        """The default start in the fitted space."""
        return self.to_z(self.fixed)

    def values(self, z: NDArray[np.float64]) -> dict[str, float]:
        """Every parameter's natural value for the fitted vector ``z``."""
        out = dict(self.fixed)
        for n, v in zip(self.names, z, strict=True):
            out[n] = self._inv(n, float(v))
        if self.beta_sum_one:
            out["beta4"] = 1.0 - out["beta1"] - out["beta2"] - out["beta3"]
        return out

    def values_many(self, zs: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        """:meth:`values` of every row of ``zs`` ``(k, d)``: each parameter's ``(k,)`` array
        (held ones repeated), the same numbers row by row.

        >>> sp = ParameterSpace.build(["f_mat", "alpha"], "cubic")
        >>> v = sp.values_many(np.array([[0.0, 0.9], [np.log(2.0), 1.0]]))
        >>> v["f_mat"].round(3).tolist(), v["beta4"].shape
        ([1.0, 2.0], (2,))
        """
        zs = np.atleast_2d(np.asarray(zs, dtype=float))
        k = zs.shape[0]
        held = np.repeat(np.array([list(self.fixed.values())], dtype=float), k, axis=0)
        out = dict(zip(self.fixed, held.T, strict=True))
        for j, n in enumerate(self.names):
            out[n] = np.exp(zs[:, j]) if n in LOG_PARAMS else zs[:, j].copy()
        if self.beta_sum_one:
            out["beta4"] = 1.0 - out["beta1"] - out["beta2"] - out["beta3"]
        return out

    def natural_stderr(self, z: NDArray[np.float64],
                       se_z: NDArray[np.float64]) -> dict[str, float]:
        """Standard errors in natural units (delta method through the transform)."""
        out = {}
        for n, zi, si in zip(self.names, z, se_z, strict=True):
            out[n] = float(np.exp(zi) * si) if n in LOG_PARAMS else float(si)
        return out
