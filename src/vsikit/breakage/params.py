"""Rock breakage parameters and the thesis's published Table 3."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field, replace
from importlib import resources

import numpy as np

from vsikit.breakage.appearance import DEFAULT_BETA, CubicAppearance
from vsikit.breakage.convention import DEFAULT_CONVENTION, EnergyConvention, get_convention
from vsikit.breakage.uncertainty import ParameterUncertainty
from vsikit.errors import InputError


@dataclass(frozen=True)
class RockParameters:
    """Breakage parameters of a rock for the selection-breakage model.

    Parameters
    ----------
    f_mat:
        Material breakage property ``f_mat`` (thesis Eq. 1): kg/(kJ·mm) in the default
        convention (numerically the same as kg/(J·m)).
    e0_min:
        Threshold scale ``E0_min``: ``W_m,min = E0_min x^(-alpha)``, in kJ/kg·mm^alpha
        in the default convention (``x`` in mm, energies in kJ/kg).
    alpha:
        Size exponent of the threshold (dimensionless, typically 0.8 - 1.0).
    beta:
        Cubic appearance coefficients beta1..beta4 (thesis Eq. 2).
    name:
        A label (site, rock type) for reports.
    convention:
        Name of the energy convention the values belong to
        (:mod:`vsikit.breakage.convention`; ``"vabs-mm-kj"`` by default).
    uncertainty:
        The calibration's parameter uncertainty, if known (for prediction bands).
    top_size_mm:
        Top size (mm) of the feeds the values were obtained on, if known.
    energy_source:
        Identifier of the energy source the values were calibrated under
        (:mod:`vsikit.vsi.energy_id`, e.g. ``"default"``), as a database rock carries it;
        ``None`` for values given by hand (never checked). ``VSICrusher`` warns when its
        energy source does not match.

    Examples
    --------
    >>> rock = RockParameters(f_mat=1.36, e0_min=15.45, alpha=0.85, name="Källered")
    >>> rock.beta == DEFAULT_BETA
    True
    """

    f_mat: float
    e0_min: float
    alpha: float
    beta: tuple[float, float, float, float] = DEFAULT_BETA
    name: str = ""
    convention: str = DEFAULT_CONVENTION
    uncertainty: ParameterUncertainty | None = field(default=None, compare=False, repr=False)
    top_size_mm: float | None = field(default=None, compare=False)
    energy_source: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "convention", get_convention(self.convention).name)
        for key in ("f_mat", "e0_min", "alpha"):
            v = float(getattr(self, key))
            if not np.isfinite(v) or v < 0:
                raise InputError(f"must be a finite number >= 0, got {v}", field=key)
            object.__setattr__(self, key, v)
        if len(tuple(self.beta)) != 4:
            raise InputError("beta needs four coefficients beta1..beta4", field="beta")
        object.__setattr__(self, "beta", tuple(float(b) for b in self.beta))

    @property
    def energy_convention(self) -> EnergyConvention:
        """The :class:`~vsikit.breakage.convention.EnergyConvention` of these values."""
        return get_convention(self.convention)

    @property
    def appearance(self) -> CubicAppearance:
        """The cubic appearance function of these parameters."""
        return CubicAppearance(self.beta)

    def with_values(self, **changes: object) -> RockParameters:
        """A copy with some fields changed."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def as_dict(self) -> dict[str, object]:
        """Plain values for JSON."""
        return {"f_mat": self.f_mat, "e0_min": self.e0_min, "alpha": self.alpha,
                "beta": list(self.beta), "name": self.name,
                "energy_convention": self.convention}


@dataclass(frozen=True)
class PublishedRock:
    """One row of the thesis's Table 3 (Grunditz 2021, Paper C)."""

    rock_type: str
    site: str
    top_size_mm: float
    feed_source: str
    params: RockParameters = field(repr=False)
    flags: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """``"Rock type, Site (top size mm)"``."""
        return f"{self.rock_type}, {self.site} ({self.top_size_mm:g} mm)"


def thesis_table3() -> list[PublishedRock]:
    """The 19 published rows of the thesis's Table 3, with the default beta.

    The values are read in the default energy convention (``vabs-mm-kj``). ``flags``
    marks rows a rock-type band should leave out: ``duplicate`` (a row identical to an
    earlier one, likely a transcription error) and ``non-breaking`` (no class of a 0/top
    feed of its own top size is selected at any tip speed from 50 to 85 m/s on the 0.255 m
    reference rotor, docs/model.md).

    >>> rows = thesis_table3()
    >>> len(rows), rows[0].site, rows[0].params.f_mat
    (19, 'Ubbarp', 0.25)
    >>> [(r.site, r.flags) for r in rows if r.flags]
    [('Össjö', ('non-breaking',)), ('Gävle', ('non-breaking',)), ('Gåsgruvan', ('duplicate',))]
    """
    text = resources.files("vsikit.data").joinpath("thesis_table3.csv").read_text("utf-8")
    out = []
    for r in csv.DictReader(text.splitlines()):
        label = f"{r['rock_type']}, {r['site']} ({r['top_size_mm']} mm)"
        params = RockParameters(float(r["f_mat"]), float(r["e0_min"]), float(r["alpha"]),
                                name=label, top_size_mm=float(r["top_size_mm"]))
        flags = tuple(f for f in (r.get("flags") or "").split(";") if f)
        out.append(PublishedRock(r["rock_type"], r["site"], float(r["top_size_mm"]),
                                 r["feed_source"], params, flags))
    return out
