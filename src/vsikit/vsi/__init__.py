"""Rotor kinematics, impact-energy sources and the VSI crusher unit."""

from vsikit.vsi.crusher import DEFAULT_DRIVE_EFFICIENCY, DEFAULT_NO_LOAD_POWER_KW, VSICrusher
from vsikit.vsi.energy import AnalyticEnergy, EnergySource, FixedEnergy
from vsikit.vsi.kinematics import ExitKinematics, ExitVelocity, rpm_from_tip_speed, tip_speed_m_s
from vsikit.vsi.summary import prediction_summary

__all__ = [
    "DEFAULT_DRIVE_EFFICIENCY",
    "DEFAULT_NO_LOAD_POWER_KW",
    "AnalyticEnergy",
    "EnergySource",
    "ExitKinematics",
    "ExitVelocity",
    "FixedEnergy",
    "VSICrusher",
    "prediction_summary",
    "rpm_from_tip_speed",
    "tip_speed_m_s",
]
