"""Unit strings to SI factors (sixdof_id.io.units)."""

import math

import pytest

from sixdof_id.io.units import (
    UnitError,
    UnitSystem,
    canonical_kind,
    factor,
    kind_of,
    parse_unit,
    si_unit,
)

#: SI factor of each unit string, by unit kind (SI = 1)
FACTORS = {
    "length": {"m": 1.0, "mm": 1e-3, "MM": 1e-3, "cm": 1e-2, "km": 1e3, "meter": 1.0,
               "millimeter": 1e-3, "inch": 0.0254, "foot": 0.3048},
    "angle": {"rad": 1.0, "radian": 1.0, "deg": math.pi / 180, "degree": math.pi / 180,
              "°": math.pi / 180},
    "force": {"N": 1.0, "newton": 1.0, "kN": 1e3, "mN": 1e-3, "lbf": 4.4482216152605,
              "pound_force": 4.4482216152605, "kgf": 9.80665, "kilogram_force": 9.80665},
    "torque": {"N*m": 1.0, "N·m": 1.0, "N-m": 1.0, "N.m": 1.0, "Nm": 1.0, "N*mm": 1e-3,
               "newton_mm": 1e-3, "newton-mm": 1e-3, "newton-meter": 1.0, "kN*m": 1e3,
               "lbf*ft": 4.4482216152605 * 0.3048},
    "moment": {"N*mm": 1e-3},
    "mass": {"kg": 1.0, "g": 1e-3, "tonne": 1e3, "pound": 0.45359237},
    "time": {"s": 1.0, "sec": 1.0, "second": 1.0, "ms": 1e-3, "millisecond": 1e-3, "min": 60.0},
    "velocity": {"mm/sec": 1e-3, "meter/sec": 1.0, "km/h": 1000 / 3600},
    "acceleration": {"mm/sec**2": 1e-3, "m/s^2": 1.0, "m/s2": 1.0, "m/s²": 1.0, "m s-2": 1.0,
                     "mm/ms^2": 1e3},
    "angular_velocity": {"deg/sec": math.pi / 180, "rad/s": 1.0, "rpm": 2 * math.pi / 60},
    "angular_acceleration": {"deg/sec**2": math.pi / 180, "rad/sec**2": 1.0},
    "dimensionless": {"": 1.0},
}  # fmt: skip


@pytest.mark.parametrize(
    ("kind", "unit", "expected"),
    [(kind, unit, f) for kind, units in FACTORS.items() for unit, f in units.items()],
)
def test_factor(kind, unit, expected):
    assert factor(kind, unit) == pytest.approx(expected, rel=1e-15)


def test_conversions_as_numbers():
    # 123.4 mm is 0.1234 m; 90 deg is pi/2 rad; 1500 N*mm is 1.5 N*m
    assert 123.4 * factor("length", "mm") == pytest.approx(0.1234, rel=1e-15)
    assert 90 * factor("angle", "deg") == pytest.approx(math.pi / 2, rel=1e-15)
    assert 1500 * factor("torque", "N*mm") == pytest.approx(1.5, rel=1e-15)
    assert 9806.65 * factor("acceleration", "mm/sec**2") == pytest.approx(9.80665, rel=1e-15)


def test_unknown_unit_names_unit_and_kind():
    with pytest.raises(UnitError, match=r"unknown length unit 'furlong'; expected one of m, mm"):
        factor("length", "furlong")
    with pytest.raises(ValueError, match=r"unknown torque unit 'N\*furlong'"):
        factor("torque", "N*furlong")


def test_unit_of_another_kind():
    with pytest.raises(UnitError, match=r"'N\*m' is not a force unit \(a torque unit\)"):
        factor("force", "N*m")
    with pytest.raises(UnitError, match=r"'mm/s' is not an acceleration unit"):
        factor("acceleration", "mm/s")


@pytest.mark.parametrize("bad", ["N*", "/m", "deg//s", "m**", "N m )"])
def test_malformed_unit(bad):
    with pytest.raises(UnitError, match=repr(bad).replace("*", r"\*").replace(")", r"\)")):
        factor("torque", bad)


def test_unknown_kind():
    with pytest.raises(UnitError, match=r"unknown unit kind 'speediness'"):
        factor("speediness", "m/s")


def test_case_folding_only_when_unambiguous():
    assert factor("mass", "Mg") == 1e3  # megagram
    assert factor("mass", "mg") == 1e-6  # milligram
    with pytest.raises(UnitError):
        factor("mass", "MG")  # could be either
    assert factor("time", "SEC") == 1.0
    assert factor("angle", "DEG") == pytest.approx(math.pi / 180)


def test_parse_unit_and_kind_of():
    scale, dim = parse_unit("newton-mm")
    assert scale == pytest.approx(1e-3)
    assert dim == (2, 1, -2, 0)
    assert kind_of("newton-mm") == "torque"
    assert kind_of("deg/sec**2") == "angular_acceleration"
    assert kind_of("meter/sec") == "velocity"
    assert kind_of("kg*m^2") == "inertia"
    assert canonical_kind("moment") == "torque"
    assert si_unit("moment") == "N*m"


def test_unit_system_derives_kinds():
    us = UnitSystem.from_mapping({"length": "mm", "angle": "deg", "force": "newton"})
    assert us.factor("torque") == pytest.approx(1e-3)
    assert us.unit("torque") == "newton*mm"
    assert us.factor("velocity") == pytest.approx(1e-3)
    assert us.factor("acceleration") == pytest.approx(1e-3)
    assert us.unit("acceleration") == "mm/s^2"
    assert us.factor("angular_velocity") == pytest.approx(math.pi / 180)
    assert us.factor("angular_acceleration") == pytest.approx(math.pi / 180)
    assert us.factor("mass") == 1.0
    assert not us.is_si()


def test_unit_system_explicit_moment_wins():
    # the YAML's data.units spells the torque kind "moment"
    us = UnitSystem.from_mapping({"length": "m", "force": "N", "moment": "N*mm"})
    assert us.factor("torque") == pytest.approx(1e-3)
    assert UnitSystem.from_mapping(None).is_si()
    assert UnitSystem.from_mapping({"length": "m", "moment": "N*m"}).is_si()


def test_unit_system_rejects_bad_entry():
    with pytest.raises(UnitError, match=r"unknown length unit 'cubit'"):
        UnitSystem.from_mapping({"length": "cubit"})
    with pytest.raises(UnitError, match=r"'deg' is not a length unit"):
        UnitSystem.from_mapping({"length": "deg"})
