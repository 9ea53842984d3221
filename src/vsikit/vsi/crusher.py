"""The VSI crusher unit: feed PSD (with mass flow) in, product PSD out (docs/model.md)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsikit import bounds
from vsikit.breakage.appearance import J_KG_PER_KWH_T, Appearance
from vsikit.breakage.convention import DEFAULT_CONVENTION, LEGACY_CONVENTION, convert_parameters
from vsikit.breakage.kernel import apply_impacts
from vsikit.breakage.matrix import breakage_matrix
from vsikit.breakage.params import RockParameters
from vsikit.errors import InputError, check_positive
from vsikit.psd.distribution import PSD
from vsikit.psd.grid import SizeGrid
from vsikit.vsi.energy import AnalyticEnergy, EnergySource, surface_energy_ratio
from vsikit.vsi.energy_id import mismatch as energy_mismatch
from vsikit.vsi.kinematics import ExitKinematics
from vsikit.vsi.rock_selection import progeny_energies, rock_class_selection
from vsikit.vsi.t_family_transfer import scaled_energies, t_family_transfer

#: Default drive efficiency (motor, belts, bearings): electrical power in = rotor work / 0.9.
DEFAULT_DRIVE_EFFICIENCY = 0.9
#: Default no-load (idle) power in kW: an assumption for a mid-size VSI; use the data sheet.
DEFAULT_NO_LOAD_POWER_KW = 15.0


#: Tip speed (m/s) at which a legacy rock's energy is matched to the default source's mean:
#: the middle of the speeds Table 3's rocks were calibrated at (60 - 85 m/s).
CONVERSION_TIP_SPEED_M_S = 70.0


def legacy_energy_ratio() -> float:
    """``r`` = mean impact energy of the default analytic source / ``v_tip^2`` at
    :data:`CONVERSION_TIP_SPEED_M_S` (the legacy convention's ``W = v_tip^2`` to the default's).

    >>> 0.6 < legacy_energy_ratio() < 0.9
    True
    """
    v = CONVERSION_TIP_SPEED_M_S
    return float(AnalyticEnergy().mean_energy_j_kg(v)[0]) / v**2


def in_default_convention(rock: RockParameters) -> tuple[RockParameters, str | None]:
    """``rock`` in the default energy convention, and a warning text if it was converted.

    A rock of the legacy convention (``si-vtip2``: SI units, one energy ``W = v_tip^2``) is
    converted to ``vabs-mm-kj`` with the ratio ``r`` of the default analytic source's mean
    energy to ``v_tip^2`` at :data:`CONVERSION_TIP_SPEED_M_S` (:func:`legacy_energy_ratio`;
    about 0.74, derived from the shipped DEM table when first used): with one energy
    ``r v_tip^2`` its selection at every size and speed is unchanged; the default spread
    then smooths it in speed.

    >>> old = RockParameters(1.0, 20.0, 0.9, convention="si-vtip2", name="old")
    >>> new, msg = in_default_convention(old)
    >>> r = legacy_energy_ratio()
    >>> new.convention, round(new.f_mat * r, 9), round(new.e0_min / r, 4), msg is not None
    ('vabs-mm-kj', 1.0, 10.0237, True)
    """
    if rock.convention == DEFAULT_CONVENTION:
        return rock, None
    if rock.convention != LEGACY_CONVENTION:  # pragma: no cover - only two conventions exist
        raise InputError(f"no conversion from energy convention {rock.convention!r}",
                         field="energy_convention")
    ratio = legacy_energy_ratio()
    f, e0 = convert_parameters(rock.f_mat, rock.e0_min, rock.alpha, rock.convention,
                               DEFAULT_CONVENTION, ratio)
    new = replace(rock, f_mat=f, e0_min=e0, convention=DEFAULT_CONVENTION, uncertainty=None)
    msg = (f"rock {rock.name or '(unnamed)'} belongs to energy convention {rock.convention} "
           f"(SI units, W = v_tip^2); converted to {DEFAULT_CONVENTION}: f_mat {rock.f_mat:g} "
           f"-> {f:.4g}, E0_min {rock.e0_min:g} -> {e0:.4g} (exact for the mean energy; "
           "recalibrate on the site's cuts for the collision spectrum)")
    return new, msg


class EnergyMismatchWarning(UserWarning):
    """A stored rock is used with an energy source other than the one it was calibrated
    under (:func:`vsikit.vsi.energy_id.mismatch`)."""


@lru_cache(maxsize=1024)  # 2 KB each on the default grid; a band's 200 draws fit
def _cached_b(grid: SizeGrid, appearance: Any) -> NDArray[np.float64]:
    """The breakage matrix of ``appearance`` on ``grid``, remembered."""
    return breakage_matrix(grid, appearance)


#: Batches of at most this many tip speeds have their selections and transfers remembered.
REMEMBERED_SPEEDS = 16


def _remembered(vsi: VSICrusher, method: str, grid: SizeGrid, tip_speeds_m_s: ArrayLike
                ) -> list[NDArray[np.float64]]:
    """``vsi.<method>(grid, v)`` after checking the speeds; a few speeds are remembered per
    machine (an equal machine finds them too), a long batch is computed."""
    v = np.atleast_1d(np.asarray(tip_speeds_m_s, dtype=float))
    if np.any(v < 0) or not np.all(np.isfinite(v)):
        raise InputError("tip speeds must be finite and >= 0 m/s", field="tip_speed_m_s")
    if v.size <= REMEMBERED_SPEEDS:
        try:
            return list(_cached_arrays(vsi, method, grid, tuple(v.tolist())))
        except TypeError:  # an unhashable part (an energy table's arrays): computed
            pass
    out: list[NDArray[np.float64]] = getattr(vsi, method)(grid, v)
    return out


@lru_cache(maxsize=128)
def _cached_arrays(vsi: VSICrusher, method: str, grid: SizeGrid, speeds: tuple[float, ...]
                   ) -> tuple[NDArray[np.float64], ...]:
    """The arrays of ``vsi.<method>`` at ``speeds``, as read-only copies."""
    out = tuple(np.array(a) for a in getattr(vsi, method)(grid, np.array(speeds)))
    for a in out:
        a.flags.writeable = False
    return out


@dataclass(frozen=True)
class VSICrusher:
    """A vertical shaft impact crusher as a selection-breakage unit.

    Parameters
    ----------
    rotor_radius_m:
        Rotor radius (m).
    tip_speed_m_s:
        Rotor tip speed (m/s).
    rock:
        The rock's breakage parameters (f_mat, E0_min, alpha, beta). A rock of the legacy
        energy convention is converted to the default one with a warning
        (:func:`in_default_convention`). A rock that names the energy source it was
        calibrated under (``rock.energy_source``) and meets another one here gives an
        :class:`EnergyMismatchWarning` naming both.
    energy_source:
        Where impact energies come from (analytic exit energy by default).
    appearance:
        Progeny model overriding the rock's; ``None`` uses the rock's own: the JK t-family
        per impact energy and class for a rock with ``progeny="t10"``, else the cubic of
        ``rock.beta`` (thesis Eq. 2).
    impacts:
        Number of successive impacts ``k`` (1 by default: the thesis finds one large
        collision per particle).
    later_impact_energy_ratio:
        Energy of each later impact relative to the one before (0 - 1).
    drive_efficiency:
        Rotor work / electrical power (0 - 1].
    no_load_power_kw:
        Power drawn when running empty (kW).
    max_motor_power_kw:
        Installed motor power (kW), for limit checks; ``None`` = not set.
    surface_breakage:
        Apply the rock's surface breakage (abrasion, chipping of the particles that do not
        break in body; rock-on-rock crushing). ``False`` switches it off (an anvil ring).

    Examples
    --------
    >>> from vsikit.psd import RosinRammler
    >>> rock = RockParameters(f_mat=1.36, e0_min=15.45, alpha=0.85)
    >>> vsi = VSICrusher(rotor_radius_m=0.255, tip_speed_m_s=70.0, rock=rock)
    >>> feed = RosinRammler(8.0, 1.5).to_psd(mass_flow_tph=100.0)
    >>> prod = vsi.product(feed)
    >>> prod.mass_flow_tph, prod.p80_mm < feed.p80_mm
    (100.0, True)
    >>> round(vsi.specific_energy_kwh_t(100.0), 3)
    2.134
    """

    rotor_radius_m: float
    tip_speed_m_s: float
    rock: RockParameters
    energy_source: EnergySource = field(default_factory=AnalyticEnergy)
    appearance: Appearance | None = None
    impacts: int = 1
    later_impact_energy_ratio: float = 0.5
    drive_efficiency: float = DEFAULT_DRIVE_EFFICIENCY
    no_load_power_kw: float = DEFAULT_NO_LOAD_POWER_KW
    max_motor_power_kw: float | None = None
    name: str = "vsi"
    surface_breakage: bool = True

    def __post_init__(self) -> None:
        bounds.check("rotor_radius_m", self.rotor_radius_m)
        bounds.check("tip_speed_m_s", self.tip_speed_m_s)
        if int(self.impacts) != self.impacts or self.impacts < 1:
            raise InputError(f"must be a whole number >= 1, got {self.impacts}", field="impacts")
        if not 0.0 <= self.later_impact_energy_ratio <= 1.0:
            raise InputError("must lie in 0 - 1", field="later_impact_energy_ratio")
        if not 0.0 < self.drive_efficiency <= 1.0:
            raise InputError("must lie in (0, 1]", field="drive_efficiency")
        check_positive(self.no_load_power_kw, "no_load_power_kw", allow_zero=True)
        mismatch = energy_mismatch(self.rock.energy_source, self.energy_source)
        if mismatch is not None:
            warnings.warn(EnergyMismatchWarning(
                f"{self.rock.name or 'rock'}: {mismatch}; its product is not what its "
                "calibration predicts"), stacklevel=3)
        rock, msg = in_default_convention(self.rock)
        if msg is not None:
            warnings.warn(msg, UserWarning, stacklevel=3)
            object.__setattr__(self, "rock", rock)

    def with_tip_speed(self, tip_speed_m_s: float) -> VSICrusher:
        """The same machine at another tip speed."""
        return replace(self, tip_speed_m_s=float(tip_speed_m_s))

    @property
    def appearance_model(self) -> Appearance:
        """The progeny model in use."""
        return self.appearance if self.appearance is not None else self.rock.appearance

    def breakage_matrix(self, grid: SizeGrid) -> NDArray[np.float64]:
        """The breakage matrix ``b`` on ``grid`` (cached per grid and appearance)."""
        appearance: Any = self.appearance_model
        return _cached_b(grid, appearance)

    def selections(self, grid: SizeGrid, tip_speeds_m_s: ArrayLike) -> list[NDArray[np.float64]]:
        """Selection vectors ``S`` for each impact, each shaped ``(m, n)`` (read-only for a
        few speeds: remembered per machine, as a plant's recycle loop asks again)."""
        return _remembered(self, "_selections", grid, tip_speeds_m_s)

    def _selections(self, grid: SizeGrid, v: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """:meth:`selections` computed."""
        energies, weights = self.energy_source.class_energies(grid, v, self.rotor_radius_m)
        x = grid.representative_m
        out = []
        for k in range(self.impacts):
            e = scaled_energies(energies, self.later_impact_energy_ratio**k)
            out.append(rock_class_selection(x, e, weights, self.rock))
        return out

    def breakage_matrices(self, grid: SizeGrid, tip_speeds_m_s: ArrayLike
                          ) -> NDArray[np.float64]:
        """``b`` per tip speed, shape ``(m, n, n)``: energy-dependent progeny vary with speed.

        An appearance with ``at_energy`` (:class:`~vsikit.breakage.EnergyT10Appearance`) is
        evaluated at each speed's mean impact energy (kWh/t); any other gives one ``b``.
        """
        v = np.atleast_1d(np.asarray(tip_speeds_m_s, dtype=float))
        app: Any = self.appearance_model
        if not hasattr(app, "at_energy"):
            return np.broadcast_to(self.breakage_matrix(grid), (v.size, grid.n_classes,
                                                                 grid.n_classes))
        e, w = self.energy_source.class_energies(grid, v, self.rotor_radius_m)
        mean_kwh_t = (e * w).sum(axis=2).mean(axis=1) / J_KG_PER_KWH_T
        return np.array([_cached_b(grid, app.at_energy(round(float(m), 9))) for m in mean_kwh_t])

    @property
    def per_impact_progeny(self) -> bool:
        """Whether the product needs the per-impact path: the rock's t-family progeny (no
        ``appearance`` override) or active surface breakage."""
        return (self.appearance is None and self.rock.t10_progeny is not None) or \
            self.surface_active

    @property
    def surface_active(self) -> bool:
        """Whether surface breakage applies (switched on and the rock's rate above 0)."""
        return self.surface_breakage and self.rock.surface_model.active

    def transfer_matrices(self, grid: SizeGrid, tip_speeds_m_s: ArrayLike
                          ) -> list[NDArray[np.float64]]:
        """One matrix ``T`` per impact, shape ``(m, n, n)``: ``p' = T p`` for class fractions.

        Per tip speed, class ``j`` and energy quantile ``q`` (weight ``w``, energy ``W``):
        ``S_jq`` from the rock's selection (Eq. 1 or the log-normal strength); broken
        mass goes to the t-family of ``t10(W_jq)`` (at the size-normalised energy under the
        log-normal strength) or the cubic; the unbroken share ``1 - S_jq`` loses
        ``a(r W_jq)`` to the surface progeny (``r`` the DEM's rock-on-rock contact energy
        over the impact). Columns of ``T`` sum to 1 (mass is conserved). Read-only for a
        few speeds (remembered).
        """
        return _remembered(self, "_transfer_matrices", grid, tip_speeds_m_s)

    def _transfer_matrices(self, grid: SizeGrid, v: NDArray[np.float64]
                           ) -> list[NDArray[np.float64]]:
        """:meth:`transfer_matrices` computed."""
        energies, weights = self.energy_source.class_energies(grid, v, self.rotor_radius_m)
        n = grid.n_classes
        x = grid.representative_m
        r = self.rock
        app: Any = self.appearance_model
        progeny = r.t10_progeny if self.appearance is None else None
        if progeny is None and hasattr(app, "at_energy"):
            bs_stream = self.breakage_matrices(grid, v)
        else:
            bs_stream = None
        surface = r.surface_model if self.surface_active else None
        ratio = surface_energy_ratio(grid, v)[:, :, None] if surface is not None else None
        eye = np.eye(n)
        out = []
        for k in range(self.impacts):
            e = scaled_energies(energies, self.later_impact_energy_ratio**k)
            s_q = rock_class_selection(x, e, weights, r, per_quantile=True)
            ws = weights * s_q  # (m, n, q) broken share per quantile
            if progeny is not None:
                t = t_family_transfer(grid, progeny, progeny_energies(x, e, r), ws)
            else:
                s_tot = ws.sum(axis=2)
                bmat = bs_stream if bs_stream is not None else self.breakage_matrix(grid)[None]
                t = bmat * s_tot[:, None, :]
                t = np.array(t)  # own copy to add to
            lost = ws.sum(axis=2)
            if surface is not None and ratio is not None:
                a = np.sum(weights * (1.0 - s_q) * surface.mass_loss(ratio * e), axis=2)
                a[:, -1] = 0.0  # the pan cannot get finer
                t = t + _cached_b(grid, surface)[None] * a[:, None, :]
                lost = lost + a
            t = t + eye[None] * (1.0 - lost)[:, None, :]
            out.append(t)
        return out

    def product_fractions(self, grid: SizeGrid, feed_fractions: ArrayLike,
                          tip_speeds_m_s: ArrayLike) -> NDArray[np.float64]:
        """Product class fractions for a batch of tip speeds, shape ``(m, n)`` (vectorised)."""
        app: Any = self.appearance_model
        if self.per_impact_progeny:
            m = np.atleast_1d(np.asarray(tip_speeds_m_s, dtype=float)).size
            p = np.broadcast_to(np.asarray(feed_fractions, dtype=float), (m, grid.n_classes))
            for t in self.transfer_matrices(grid, tip_speeds_m_s):
                p = np.einsum("mij,mj->mi", t, p)
            return p
        if hasattr(app, "at_energy"):  # energy-dependent progeny: one b per tip speed
            bs = self.breakage_matrices(grid, tip_speeds_m_s)
            p = np.broadcast_to(np.asarray(feed_fractions, dtype=float),
                                (np.atleast_1d(tip_speeds_m_s).size, grid.n_classes))
            for s in self.selections(grid, tip_speeds_m_s):
                broken = s * p
                p = np.einsum("mj,mij->mi", broken, bs) + (p - broken)
            return p
        f = np.asarray(feed_fractions, dtype=float)
        if f.ndim > 1:
            f = np.broadcast_to(f, (np.atleast_1d(tip_speeds_m_s).size, grid.n_classes))
        return apply_impacts(self.breakage_matrix(grid), f,
                             self.selections(grid, tip_speeds_m_s))

    def broken_shares(self, grid: SizeGrid, tip_speeds_m_s: ArrayLike
                      ) -> NDArray[np.float64]:
        """Share of each class that leaves it at the first impact (body breakage and
        surface loss), shape ``(m, n)``: ``1 - T_jj``."""
        t = self.transfer_matrices(grid, tip_speeds_m_s)[0]
        return 1.0 - np.diagonal(t, axis1=1, axis2=2)

    def product(self, feed: PSD) -> PSD:
        """Product PSD of ``feed`` at this machine's tip speed; the mass flow is kept."""
        frac = self.product_fractions(feed.grid, feed.fractions, [self.tip_speed_m_s])[0]
        frac = np.clip(frac, 0.0, None)
        frac /= frac.sum()
        return PSD(feed.grid, frac, feed.mass_flow_tph, name=f"{self.name} product")

    # ------------------------------------------------------------------ power
    def specific_rotor_work_j_kg(self) -> float:
        """Work the rotor does on each kg of rock (J/kg), from the exit kinematics."""
        src = self.energy_source
        kin = getattr(src, "kinematics", None)
        if kin is None:
            kin = ExitKinematics()
        return float(kin.specific_rotor_work_j_kg(self.tip_speed_m_s))

    def power_kw(self, feed_rate_tph: float) -> float:
        """Electrical power (kW): rotor work x throughput / drive efficiency + no-load power."""
        q = check_positive(feed_rate_tph, "feed_rate_tph", allow_zero=True)
        kg_s = q * 1000.0 / 3600.0
        return kg_s * self.specific_rotor_work_j_kg() / 1000.0 / self.drive_efficiency + \
            self.no_load_power_kw

    def specific_energy_kwh_t(self, feed_rate_tph: float) -> float:
        """Electrical energy per tonne of feed (kWh/t) at ``feed_rate_tph``."""
        q = check_positive(feed_rate_tph, "feed_rate_tph")
        return self.power_kw(q) / q

    def describe(self) -> dict[str, object]:
        """Settings as plain values for JSON and reports."""
        return {"rotor_radius_m": self.rotor_radius_m, "tip_speed_m_s": self.tip_speed_m_s,
                "impacts": self.impacts, "rock": self.rock.as_dict(),
                "energy_source": self.energy_source.describe()}
