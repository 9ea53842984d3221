"""Form descriptions of plant units: each parameter with its value, unit, default and bounds.

Everything comes from the unit models themselves: the parameters are the dataclass
fields, the defaults their defaults, the descriptions the class docstring's
``Parameters`` section, and the bounds are the ranges the model's own validation
reports when it is handed an absurd value (so the form can never disagree with the
model's check). Physical units are read from the parameter-name suffix (``_mm``,
``_m_s``, ``_tph``, ...). Where the plant loader's plausibility bounds
(:mod:`vsikit.bounds`, checked before a unit is built) are narrower, the form shows those.

Examples
--------
>>> from vsikit.plant.units import VSIUnit
>>> vsi = VSIUnit(name="vsi", rotor_radius_m=0.255, tip_speed_m_s=70.0, f_mat=1.36,
...               e0_min=15.45, alpha=0.85)
>>> f = {p["name"]: p for p in unit_form(vsi)["params"]}
>>> f["tip_speed_m_s"]["unit"], f["tip_speed_m_s"]["bounds"], f["friction"]["default"]
('m/s', '[20, 150]', 0.5)
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import re
from typing import Any

from vsikit.bounds import BOUNDS, PARAMETER_QUANTITY
from vsikit.errors import InputError
from vsikit.plant.units import UNIT_TYPES, Unit

#: Parameter-name suffix -> unit shown in the form (longest suffix first).
SUFFIX_UNITS: tuple[tuple[str, str], ...] = (
    ("_kwh_t", "kWh/t"), ("_t_kwh", "t/kWh"), ("_kg_kj", "kg/kJ"), ("_kj_kg", "kJ/kg"),
    ("_t_m3", "t/m³"), ("_j_kg", "J/kg"), ("_m_s", "m/s"),
    ("_tph_mm", "t/h per mm"), ("_tph", "t/h"), ("_mm", "mm"), ("_m2", "m²"),
    ("_kw_per_m2", "kW/m²"), ("_kw", "kW"), ("_deg", "°"), ("_pct", "%"), ("_rpm", "rpm"),
    ("_m", "m"),
)
#: Units of the rock parameters, whose names carry none.
NAMED_UNITS = {"f_mat": "kg/(kJ·mm)", "e0_min": "kJ/kg·mm^alpha", "alpha": "-", "beta": "-",
               "t10_rate": "t/kWh"}
_ROLE = re.compile(r":\w+:`~?([^`]*)`")
_BOUNDS = re.compile(r"must lie in ([\[(][^\])]*[\])])")


def unit_of(param: str) -> str:
    """The physical unit of a parameter, from its name.

    >>> unit_of("tip_speed_m_s"), unit_of("apertures_mm"), unit_of("f_mat"), unit_of("k3")
    ('m/s', 'mm', 'kg/(kJ·mm)', '')
    >>> unit_of("e50_kj_kg"), unit_of("t10_rate_t_kwh"), unit_of("surface_rate_kg_kj")
    ('kJ/kg', 't/kWh', 'kg/kJ')
    """
    if param in NAMED_UNITS:
        return NAMED_UNITS[param]
    for suffix, unit in sorted(SUFFIX_UNITS, key=lambda s: -len(s[0])):
        if param.endswith(suffix):
            return unit
    return ""


def parameter_docs(cls: type[Unit]) -> dict[str, str]:
    """Parameter descriptions from a unit class's numpy-style docstring."""
    return _docs(inspect.getdoc(cls) or "")


@functools.cache
def _docs(doc: str) -> dict[str, str]:
    out: dict[str, str] = {}
    if "Parameters\n----------" not in doc:
        return out
    body = doc.split("Parameters\n----------", 1)[1].split("\n\n")[0]
    names: list[str] = []
    for line in body.splitlines():
        if line and not line.startswith(" ") and line.rstrip().endswith(":"):
            names = [n.strip() for n in line.rstrip(":").split(",")]
        elif names and line.strip():
            for n in names:
                out[n] = (out.get(n, "") + " " + line.strip()).strip()
    return {k: _ROLE.sub(r"\1", v).replace("``", "") for k, v in out.items()}


def _probe(unit: Unit, param: str, value: float) -> str | None:
    try:
        changes: dict[str, Any] = {param: value}
        dataclasses.replace(unit, **changes)
    except InputError as exc:
        m = _BOUNDS.search(exc.message)
        if m and (exc.field or "").split(".")[-1] == param:
            return m.group(1)
    except (TypeError, ValueError):
        return None
    return None


def bounds_of(unit: Unit, param: str) -> str | None:
    """The range a plant file may give a numeric parameter: the model's own validation
    (as it says it) within the plausibility bound the plant loader checks first
    (:mod:`vsikit.bounds`), so the form shows what solving accepts.

    >>> from vsikit.plant.units import VSIUnit
    >>> vsi = VSIUnit(name="v", rotor_radius_m=0.3, tip_speed_m_s=70, f_mat=1, e0_min=20,
    ...               alpha=0.9)
    >>> bounds_of(vsi, "rotor_radius_m"), bounds_of(vsi, "f_mat")  # model (0, 5], file 0.05-2
    ('[0.05, 2]', '[0, 100]')
    """
    current = getattr(unit, param)
    if isinstance(current, bool) or not isinstance(current, int | float | type(None)):
        return None
    model = _probe(unit, param, -1e300) or _probe(unit, param, 1e300)
    quantity = PARAMETER_QUANTITY.get(param)
    if quantity is None:
        return model
    b = BOUNDS[quantity]
    lo, lo_open, hi, hi_open = b.lo, b.lo_open, b.hi, False
    if model is not None:
        m_lo, m_hi = (float(x) for x in model[1:-1].split(","))
        if m_lo > lo or (m_lo == lo and model[0] == "("):
            lo, lo_open = m_lo, model[0] == "("
        if m_hi < hi or (m_hi == hi and model[-1] == ")"):
            hi, hi_open = m_hi, model[-1] == ")"
    return f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def _default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return None
    return list(value) if isinstance(value, tuple) else value


def _params(cls: type[Unit], unit: Unit | None, raw: dict[str, Any] | None
            ) -> list[dict[str, Any]]:
    """One entry per parameter field; values and bounds only for a built ``unit``."""
    docs = parameter_docs(cls)
    values = unit.parameters() if unit is not None else {}
    out = []
    for f in dataclasses.fields(cls):
        if f.name in ("name", "source_file"):
            continue
        required = (f.default is dataclasses.MISSING
                    and f.default_factory is dataclasses.MISSING)
        out.append({"name": f.name, "value": values.get(f.name), "default": _default(f),
                    "required": required,
                    "set": unit is not None and (raw is None or f.name in raw),
                    "unit": unit_of(f.name),
                    "bounds": None if unit is None else bounds_of(unit, f.name),
                    "help": docs.get(f.name, "")})
    return out


def unit_form(unit: Unit, raw: dict[str, Any] | None = None) -> dict[str, Any]:
    """The form of one unit: its parameters with value, unit, default, bounds and help.

    ``raw`` is the unit's table as written in the file (parameters not written show
    their default and are marked ``set: false``).
    """
    cls = type(unit)
    return {"name": unit.name, "type": unit.type_name, "inputs": list(cls.input_ports),
            "outputs": list(unit.output_ports()), "params": _params(cls, unit, raw)}


def type_form(type_name: str) -> dict[str, Any]:
    """The parameters of a unit type (for a unit that does not validate yet)."""
    cls = UNIT_TYPES.get(type_name.lower())
    if cls is None:
        raise InputError(f"unknown unit type {type_name!r}; known: " + ", ".join(UNIT_TYPES),
                         field="type")
    return {"type": cls.type_name, "inputs": list(cls.input_ports), "outputs": [],
            "params": _params(cls, None, None)}
