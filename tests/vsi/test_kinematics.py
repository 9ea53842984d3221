import numpy as np
import pytest

from vsikit.errors import InputError
from vsikit.vsi import ExitKinematics, rpm_from_tip_speed, tip_speed_m_s


def test_tip_speeds_of_the_thesis_machine():
    assert float(tip_speed_m_s(0.255, 2622)) == pytest.approx(70.0, abs=0.05)
    assert float(tip_speed_m_s(0.255, 1873)) == pytest.approx(50.0, abs=0.05)
    assert float(rpm_from_tip_speed(0.255, 70.0)) == pytest.approx(2621.4, abs=0.1)
    assert float(tip_speed_m_s(0.3, rpm_from_tip_speed(0.3, 63.0))) == pytest.approx(63.0)


@pytest.mark.parametrize("bad", [-0.1, 0.0, float("nan")])
def test_bad_radius(bad):
    with pytest.raises(InputError, match="rotor_radius_m"):
        tip_speed_m_s(bad, 1000)


def test_negative_speed_rejected():
    with pytest.raises(InputError, match="rpm"):
        tip_speed_m_s(0.25, -5)
    with pytest.raises(InputError, match="tip_speed_m_s"):
        rpm_from_tip_speed(0.25, -5)


@pytest.mark.parametrize("rho0", [0.0, 0.2, 0.5, 0.8])
def test_frictionless_exit_matches_closed_form(rho0):
    R, v = 0.255, 60.0
    omega = v / R
    ev = ExitKinematics(start_radius_ratio=rho0).exit_velocity(v)
    assert float(ev.radial_m_s) == pytest.approx(omega * np.sqrt(R**2 - (rho0 * R) ** 2),
                                                 rel=1e-9)
    assert float(ev.tangential_m_s) == pytest.approx(v)


def test_friction_and_bed_angle_slow_the_particle():
    v = 70.0
    free = float(ExitKinematics().exit_velocity(v).absolute_m_s)
    assert free == pytest.approx(np.sqrt(2) * v)
    speeds = [float(ExitKinematics(friction=mu).exit_velocity(v).absolute_m_s)
              for mu in (0.0, 0.2, 0.5, 1.0)]
    assert np.all(np.diff(speeds) < 0)
    # radial vane with friction from the centre: u = (sqrt(1 + mu^2) - mu) v
    mu = 0.5
    assert float(ExitKinematics(friction=mu).exit_velocity(v).radial_m_s) == pytest.approx(
        (np.sqrt(1 + mu**2) - mu) * v)
    tilted = ExitKinematics(friction=0.3, bed_angle_deg=30).exit_velocity(v)
    assert float(tilted.tangential_m_s) < v


def test_rotor_work_is_euler_work():
    k = ExitKinematics()
    assert float(k.specific_rotor_work_j_kg(50.0)) == pytest.approx(2500.0)


def test_bad_kinematics_settings():
    with pytest.raises(InputError, match="friction"):
        ExitKinematics(friction=-0.1)
    with pytest.raises(InputError, match="bed_angle_deg"):
        ExitKinematics(bed_angle_deg=95)
