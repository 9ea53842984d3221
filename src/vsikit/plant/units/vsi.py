"""The VSI crusher as a plant unit: a thin wrapper round :class:`vsikit.vsi.VSICrusher`.

The rock is given by its breakage parameters (``f_mat``, ``e0_min``, ``alpha``,
``beta``), or by a material name that the plant-file loader looks up. The energy is the
analytic exit energy (with optional bed friction and angle) or one fixed impact energy.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np

from vsikit.breakage.appearance import DEFAULT_BETA
from vsikit.breakage.params import MODEL_FIELDS, MODEL_NUMBERS, RockParameters
from vsikit.errors import InputError
from vsikit.plant.stream import Stream
from vsikit.plant.units.base import Unit, UnitOutput, check_range, float_tuple
from vsikit.psd.distribution import PSD
from vsikit.psd.grid import SizeGrid
from vsikit.vsi.crusher import DEFAULT_DRIVE_EFFICIENCY, DEFAULT_NO_LOAD_POWER_KW, VSICrusher
from vsikit.vsi.diagnostics import model_warnings
from vsikit.vsi.energy import AnalyticEnergy, EnergySource, FixedEnergy
from vsikit.vsi.kinematics import REFERENCE_BED_ANGLE_DEG, REFERENCE_FRICTION, ExitKinematics
from vsikit.vsi.modes import ChamberSettings, ChamberVSI

#: RockParameters' defaults of the progeny fields (one place for them).
_ROCK: dict[str, Any] = {f.name: f.default for f in fields(RockParameters)}


@dataclass(frozen=True, kw_only=True)
class VSIUnit(Unit):
    """A vertical shaft impact crusher in a plant (docs/model.md).

    Parameters
    ----------
    rotor_radius_m:
        Rotor radius (m).
    tip_speed_m_s:
        Rotor tip speed (m/s).
    f_mat, e0_min, alpha, beta:
        Rock breakage parameters (see :class:`vsikit.breakage.RockParameters`).
    progeny, t10_max, t10_rate_t_kwh, fine_slope, surface_rate_kg_kj, surface_size_ratio, \
surface_slope, selection, e50_kj_kg, strength_sd, strength_size_exp:
        The rock's progeny model, surface breakage and selection model (see
        :class:`vsikit.breakage.RockParameters`; ``"cubic"`` and no surface breakage unless
        given). A ``material = NAME`` of the material database brings its own.
    material:
        Name of the rock the parameters came from (for reports).
    impacts:
        Number of impacts per pass.
    friction, bed_angle_deg:
        Rock-bed friction and angle for the analytic exit energy (reference machine's
        0.5 and 63.33 deg by default, :class:`vsikit.vsi.ExitKinematics`).
    impact_energy_j_kg:
        One fixed impact energy (J/kg) instead of the analytic one (``None``).
    drive_efficiency, no_load_power_kw:
        Power model (see :class:`vsikit.vsi.VSICrusher`).
    max_motor_power_kw, max_feed_rate_tph:
        Capacity limits (``None`` = not set).
    cascade_pct, mode:
        Share of the feed bypassing the rotor (%) and ``"rock"`` or ``"anvil"`` (see
        :mod:`vsikit.vsi.modes`); 0 and ``"rock"`` are the full-rotor rock-bed machine.

    Examples
    --------
    >>> from vsikit.psd import RosinRammler
    >>> g = SizeGrid.default()
    >>> vsi = VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=70.0,
    ...               f_mat=1.36, e0_min=15.45, alpha=0.85)
    >>> feed = Stream.from_psd(RosinRammler(8.0, 1.5).to_psd(g, mass_flow_tph=100.0))
    >>> out = vsi.run({"feed": feed}, g)
    >>> round(out.streams["product"].tph, 9), round(out.power_kw, 1)  # rolling rotor work
    (100.0, 213.4)
    """

    rotor_radius_m: float
    tip_speed_m_s: float
    f_mat: float
    e0_min: float
    alpha: float
    beta: tuple[float, float, float, float] = DEFAULT_BETA
    progeny: str = _ROCK["progeny"]
    t10_max: float = _ROCK["t10_max"]
    t10_rate_t_kwh: float = _ROCK["t10_rate_t_kwh"]
    fine_slope: float = _ROCK["fine_slope"]
    surface_rate_kg_kj: float = _ROCK["surface_rate_kg_kj"]
    surface_size_ratio: float = _ROCK["surface_size_ratio"]
    surface_slope: float = _ROCK["surface_slope"]
    selection: str = _ROCK["selection"]
    e50_kj_kg: float = _ROCK["e50_kj_kg"]
    strength_sd: float = _ROCK["strength_sd"]
    strength_size_exp: float = _ROCK["strength_size_exp"]
    material: str = ""
    impacts: int = 1
    friction: float = REFERENCE_FRICTION
    bed_angle_deg: float = REFERENCE_BED_ANGLE_DEG
    impact_energy_j_kg: float | None = None
    drive_efficiency: float = DEFAULT_DRIVE_EFFICIENCY
    no_load_power_kw: float = DEFAULT_NO_LOAD_POWER_KW
    max_motor_power_kw: float | None = None
    max_feed_rate_tph: float | None = None
    cascade_pct: float = 0.0
    mode: str = "rock"

    type_name: ClassVar[str] = "vsi"

    def validate(self) -> None:
        check_range(self.rotor_radius_m, "rotor_radius_m", 0.0, 5.0, lo_open=True)
        check_range(self.tip_speed_m_s, "tip_speed_m_s", 0.0, 150.0)
        for key in ("f_mat", "e0_min", "alpha"):  # numbers; RockParameters checks ranges
            check_range(getattr(self, key), key)
        check_range(self.friction, "friction", 0.0, 2.0)
        check_range(self.bed_angle_deg, "bed_angle_deg", -89.0, 89.0)
        if self.impact_energy_j_kg is not None:
            check_range(self.impact_energy_j_kg, "impact_energy_j_kg", 0.0)
        for key in ("max_motor_power_kw", "max_feed_rate_tph"):
            if getattr(self, key) is not None:
                check_range(getattr(self, key), key, 0.0, lo_open=True)
        beta = float_tuple(self.beta, "beta")
        if len(beta) != 4:
            raise InputError("beta needs four coefficients beta1..beta4", field="beta")
        object.__setattr__(self, "beta", beta)
        if isinstance(self.impacts, bool) or not isinstance(self.impacts, int | float) or \
                self.impacts != int(self.impacts) or self.impacts < 1:
            raise InputError(f"must be a whole number >= 1, got {self.impacts!r}",
                             field="impacts")
        for key in MODEL_NUMBERS:
            check_range(getattr(self, key), key)
        rock = RockParameters(self.f_mat, self.e0_min, self.alpha, self.beta,
                              name=self.material,
                              **{k: getattr(self, k) for k in MODEL_FIELDS})
        source: EnergySource
        if self.impact_energy_j_kg is not None:
            source = FixedEnergy(float(self.impact_energy_j_kg))
        else:
            source = AnalyticEnergy(ExitKinematics(friction=self.friction,
                                                   bed_angle_deg=self.bed_angle_deg))
        crusher = VSICrusher(self.rotor_radius_m, float(self.tip_speed_m_s), rock,
                             energy_source=source, impacts=self.impacts,
                             drive_efficiency=self.drive_efficiency,
                             no_load_power_kw=self.no_load_power_kw,
                             max_motor_power_kw=self.max_motor_power_kw, name=self.name)
        object.__setattr__(self, "_crusher", crusher)
        settings = ChamberSettings(cascade_pct=check_range(self.cascade_pct, "cascade_pct"),
                                   mode=str(self.mode))
        object.__setattr__(self, "_chamber", ChamberVSI(crusher, settings))

    @property
    def crusher(self) -> VSICrusher:
        """The wrapped :class:`vsikit.vsi.VSICrusher`."""
        c: VSICrusher = self.__dict__["_crusher"]
        return c

    def output_ports(self) -> tuple[str, ...]:
        return ("product",)

    def run(self, inputs: Mapping[str, Stream], grid: SizeGrid) -> UnitOutput:
        feed = inputs["feed"]
        q = feed.tph
        vsi = self.crusher
        chamber: ChamberVSI = self.__dict__["_chamber"]
        if q > 0:
            frac = chamber.product_fractions(grid, feed.fractions, [vsi.tip_speed_m_s])[0]
            frac = np.clip(frac, 0.0, None)
            prod = feed.with_classes(frac * (q / frac.sum()))
        else:
            prod = feed
        power = chamber.power_kw(q)
        loads = []
        warn: list[str] = []
        if self.max_feed_rate_tph is not None:
            loads.append(q / self.max_feed_rate_tph)
            if q > self.max_feed_rate_tph:
                warn.append(f"VSI '{self.name}' is fed {q:.1f} t/h, above its capacity "
                            f"{self.max_feed_rate_tph:g} t/h")
        if self.max_motor_power_kw is not None:
            loads.append(power / self.max_motor_power_kw)
            if power > self.max_motor_power_kw:
                warn.append(f"VSI '{self.name}' draws {power:.0f} kW, above its motor rating "
                            f"{self.max_motor_power_kw:g} kW")
        info: dict[str, float | str] = {"tip_speed_m_s": vsi.tip_speed_m_s,
                                        "rpm": 60.0 * vsi.tip_speed_m_s /
                                        (2.0 * np.pi * vsi.rotor_radius_m)}
        return UnitOutput({"product": prod}, power_kw=power,
                          load_ratio=max(loads) if loads else None, info=info,
                          warnings=tuple(warn))

    def report(self, feed: Stream) -> UnitOutput:
        """The model's warnings (saturation, feed above the calibrated sizes) for the final
        feed: checked once per solve, not on every recycle pass."""
        if feed.tph <= 0:
            return UnitOutput({})
        fractions = feed.fractions
        psd = PSD(feed.grid, fractions / fractions.sum())
        return UnitOutput({}, warnings=tuple(f"VSI '{self.name}': {w.message}"
                                             for w in model_warnings(self.crusher, psd)))
