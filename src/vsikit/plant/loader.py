"""Plant files (TOML): units with parameters, connections, the size grid, solver options.

A plant file looks like::

    [plant]
    name = "VSI sand plant"

    [grid]                       # optional; the default root-2 series otherwise
    sieves_mm = [0.063, 0.125, 0.25, 0.5, 1, 2, 4, 5.6, 8, 11.2, 16, 22.4]

    [solver]                     # optional
    method = "wegstein"

    [units.feed]
    type = "feed"
    rate_tph = 150
    csv = "feed_0_16.csv"        # relative to the plant file

    [units.vsi]
    type = "vsi"
    rotor_radius_m = 0.255
    tip_speed_m_s = 70
    f_mat = 1.36
    e0_min = 15.45
    alpha = 0.85                 # or: material = "NAME" (material database)

    connections = [...]          # at the top level: "unit.port -> unit.port" strings

    [layout]                     # optional: where the drawing puts units (px, top left)
    feed = {x = 30, y = 30}      # units not named here are placed automatically

Connections may also be tables ``{from = "a.out", to = "b.feed", name = "recycle"}``.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from vsikit.bounds import check_appearance
from vsikit.errors import InputError, referenced_file
from vsikit.plant.flowsheet import Connection, Flowsheet, SolverOptions, located, make_unit
from vsikit.plant.input_checks import check_value, extended_grid
from vsikit.plant.units import UNIT_TYPES, SpecLimit, Unit
from vsikit.psd.grid import SizeGrid
from vsikit.psd.io import read_passing
from vsikit.readers import load_toml
from vsikit.text_values import text_value

_TOP_KEYS = {"plant", "grid", "solver", "units", "connections", "layout"}
#: Largest drawing coordinate of a ``[layout]`` entry (px).
LAYOUT_MAX_PX = 20_000.0


class GridExtendedWarning(UserWarning):
    """A plant file without ``[grid]`` got a grid reaching its coarsest feed."""


def load_flowsheet(path: str | Path, *, db: str | None = None) -> Flowsheet:
    """Read and validate a plant file; errors name the file, unit and field.

    Examples
    --------
    >>> import tempfile, os
    >>> d = tempfile.mkdtemp(); f = os.path.join(d, "p.toml")
    >>> _ = open(f, "w").write('''
    ... connections = ["feed.out -> pile.feed"]
    ... [units.feed]
    ... type = "feed"
    ... rate_tph = 10
    ... x63_mm = 5
    ... rr_n = 1
    ... [units.pile]
    ... type = "product"
    ... ''')
    >>> fs = load_flowsheet(f)
    >>> sorted(fs.units), fs.connections[0].stream_name
    (['feed', 'pile'], 'feed.out')
    """
    p = Path(path)
    data = load_toml(p, what="plant file")
    return flowsheet_from_dict(data, base_dir=p.parent, file=str(p), db=db)


def flowsheet_from_dict(data: Mapping[str, Any], *, base_dir: str | Path = ".",
                        file: str | None = None, db: str | None = None) -> Flowsheet:
    """Build a flowsheet from the parsed content of a plant file; a VSI unit's
    ``material`` is looked up in the material database ``db`` (``None``: ``$VSIKIT_DB`` or
    the default file)."""
    for key in data:
        if key not in _TOP_KEYS:
            raise InputError(f"unknown section; expected one of {sorted(_TOP_KEYS)}",
                             file=file, field=str(key))
    for key in ("plant", "grid", "solver", "units", "layout"):
        if key in data and not isinstance(data[key], Mapping):
            raise InputError(f"must be a table [{key}]", file=file, field=key)
    plant = dict(data.get("plant", {}))
    grid = SizeGrid.default()
    if "grid" in data:
        g = data["grid"]
        if "sieves_mm" not in g:
            raise InputError("the [grid] table needs sieves_mm", file=file, field="grid")
        sieves = g["sieves_mm"]
        if not isinstance(sieves, list):
            raise InputError("must be a list of sieve sizes in mm", file=file,
                             field="grid.sieves_mm")
        for v in sieves:
            check_value("sieves_mm", v, file=file, field="grid.sieves_mm")
        try:
            grid = SizeGrid(tuple(float(v) for v in sieves))
        except InputError as exc:
            raise InputError(exc.message, file=file, field="grid.sieves_mm") from None
    solver_opts = dict(data.get("solver", {}))
    for key, value in solver_opts.items():
        if key != "method" and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise InputError(f"must be a number, got {value!r}", file=file,
                             field=f"solver.{key}")
    try:
        solver = SolverOptions(**solver_opts)
    except TypeError as exc:
        raise InputError(f"unknown solver option: {exc}", file=file, field="solver") from None
    except InputError as exc:
        raise InputError(exc.message, file=file, field=exc.field) from None
    units_raw = data.get("units", {})
    if not isinstance(units_raw, Mapping) or not units_raw:
        raise InputError("a plant needs a [units.NAME] table per unit", file=file, field="units")
    units: dict[str, Unit] = {}
    for name, table in units_raw.items():
        if not isinstance(table, Mapping):
            raise InputError("must be a table [units.NAME] with a type", file=file,
                             field=f"units.{name}")
        units[name] = _unit_from_table(str(name), dict(table), Path(base_dir), file, db)
    raw_conns = data.get("connections", [])
    if not isinstance(raw_conns, list):
        raise InputError("must be a list of 'unit.port -> unit.port' strings", file=file,
                         field="connections")
    conns = [_connection(c, file) for c in raw_conns]
    if "grid" not in data:
        grid, needed = extended_grid(grid, units.values())
        if needed is not None:
            warnings.warn(
                f"{file or 'plant'}: no [grid] and the feed reaches {needed:.4g} mm (99.5 % "
                f"passing), above the default grid's top 90 mm: the grid is extended to "
                f"{grid.sieves[-1]:g} mm; add a [grid] table to choose the sieves",
                GridExtendedWarning, stacklevel=2)
    return Flowsheet(units, tuple(conns), grid=grid,
                     name=text_value(plant.get("name"), file=file, field="plant.name",
                                     default=file or ""),
                     solver=solver, source_file=file,
                     description=text_value(plant.get("description"), file=file,
                                            field="plant.description", default="",
                                            multiline=True),
                     layout=read_layout(data.get("layout", {}), units, file))


def read_layout(raw: Mapping[str, Any], units: Mapping[str, Any], file: str | None = None
                ) -> dict[str, tuple[float, float]]:
    """The ``[layout]`` table: unit name -> (x, y) of its box in the drawing (px).

    Each entry is ``NAME = {x = ..., y = ...}`` for a unit of the plant, with numbers from
    0 to :data:`LAYOUT_MAX_PX`; errors name ``layout.NAME`` (and the coordinate).

    Examples
    --------
    >>> read_layout({"vsi": {"x": 330, "y": 30.5}}, {"vsi": None})
    {'vsi': (330.0, 30.5)}
    >>> read_layout({"cone": {"x": 1, "y": 2}}, {"vsi": None})
    Traceback (most recent call last):
    ...
    vsikit.errors.InputError: field 'layout.cone': no unit of this name in [units]
    """
    out: dict[str, tuple[float, float]] = {}
    for name, entry in raw.items():
        where = f"layout.{name}"
        if name not in units:
            raise InputError("no unit of this name in [units]", file=file, field=where)
        if not isinstance(entry, Mapping) or set(entry) != {"x", "y"}:
            raise InputError("a layout entry is a table {x = px, y = px}", file=file,
                             field=where)
        xy = []
        for axis in ("x", "y"):
            v = entry[axis]
            if isinstance(v, bool) or not isinstance(v, int | float) \
                    or not 0 <= v <= LAYOUT_MAX_PX:
                raise InputError(f"must be a number of px from 0 to {LAYOUT_MAX_PX:g}, "
                                 f"got {v!r}", file=file, field=f"{where}.{axis}")
            xy.append(float(v))
        out[str(name)] = (xy[0], xy[1])
    return out


def _connection(item: Any, file: str | None) -> Connection:
    if isinstance(item, str):
        return Connection.parse(item, file=file)
    if isinstance(item, Mapping) and "from" in item and "to" in item:
        label = text_value(item.get("name"), file=file, field="connections.name", default="")
        return Connection.parse(f"{item['from']} -> {item['to']}", label, file=file)
    raise InputError(f"a connection is 'unit.port -> unit.port' or a table with 'from' and "
                     f"'to', got {item!r}", file=file, field="connections")


def _unit_from_table(name: str, table: dict[str, Any], base: Path, file: str | None,
                     db: str | None = None) -> Unit:
    if not name.isprintable() or any(c.isspace() or c in ".:>\"'\\/" for c in name):
        raise InputError("a unit name may not hold spaces, control characters, quotes, "
                         "slashes, '.', ':' or '>'", file=file, field=f"units.{name!r}")
    type_name = table.pop("type", None)
    if type_name is None:
        raise InputError("every unit needs a type; known: " + ", ".join(UNIT_TYPES),
                         file=file, field=f"{name}.type")
    kind = str(type_name).lower()
    params = {k: (tuple(v) if isinstance(v, list) and k != "spec" else v)
              for k, v in table.items()}
    cls = UNIT_TYPES.get(kind)
    if cls is not None:
        for key, value in params.items():
            check_value(key, value, unit_type=cls, file=file, field=f"{name}.{key}")
    if kind == "feed" and "csv" in params:
        csv = referenced_file(base, params.pop("csv"), file=file, field=f"{name}.csv")
        try:
            sieves, passing = read_passing(csv)
        except InputError as exc:
            raise InputError(exc.message, file=exc.file, row=exc.row,
                             field=exc.field or f"{name}.csv") from None
        params.update(sieves_mm=tuple(float(v) for v in sieves),
                      passing_pct=tuple(float(v) for v in passing), source_file=str(csv))
    if kind in ("product", "stockpile") and "spec" in params:
        params["spec"] = _spec(name, params["spec"], file)
    rock_keys = ("f_mat", "e0_min", "alpha")
    allow = params.pop("allow_energy_mismatch", False) if kind == "vsi" else False
    if kind == "vsi" and "material" in params:  # a name or an id, as text
        text_value(params["material"], file=file, field=f"{name}.material")
    if kind == "vsi":
        from vsikit.breakage.params import check_strength_keys

        check_strength_keys(params, file=file, prefix=f"{name}.")
    if kind == "vsi" and "material" in params and any(k not in params for k in rock_keys):
        looked_up = _material_params(name, params, allow, file, db)
        params.update({k: v for k, v in looked_up.items() if k not in params})
    if kind == "vsi":
        from vsikit.breakage.params import eq1_placeholders

        params = eq1_placeholders(params)
    if kind == "vsi" and "beta" in params:
        params["beta"] = tuple(float(b) for b in params["beta"])
        if len(params["beta"]) == 4:
            check_appearance(params["beta"], field=f"{name}.beta", file=file)
    return make_unit(kind, name, params, file=file)


def _spec(name: str, raw: Any, file: str | None) -> tuple[SpecLimit, ...]:
    items = raw if isinstance(raw, list | tuple) else [raw]
    out = []
    seen: dict[float, int] = {}
    for i, item in enumerate(items):
        if not isinstance(item, Mapping) or "sieve_mm" not in item:
            raise InputError("each spec entry is a table with sieve_mm, min_pct, max_pct",
                             file=file, field=f"{name}.spec[{i}]")
        if "min_pct" not in item and "max_pct" not in item:
            raise InputError("a spec entry needs min_pct or max_pct (or both)", file=file,
                             field=f"{name}.spec[{i}]")
        unknown = sorted(set(item) - {"sieve_mm", "min_pct", "max_pct"})
        if unknown:
            raise InputError("unknown key of a spec entry (known: sieve_mm, min_pct, max_pct)",
                             file=file, field=f"{name}.spec[{i}].{unknown[0]}")
        for key in ("sieve_mm", "min_pct", "max_pct"):
            if key in item:
                check_value(key, item[key], file=file, field=f"{name}.spec[{i}].{key}")
        try:
            out.append(SpecLimit(float(item["sieve_mm"]), float(item.get("min_pct", 0.0)),
                                 float(item.get("max_pct", 100.0))))
        except InputError as exc:
            raise located(exc, f"{name}.spec[{i}]", file) from None
        sieve = out[-1].sieve_mm
        if sieve in seen:
            raise InputError(f"sieve {sieve:g} mm is already limited by spec[{seen[sieve]}]",
                             file=file, field=f"{name}.spec[{i}].sieve_mm")
        seen[sieve] = i
    return tuple(out)


def _material_params(name: str, params: dict[str, Any], allow: Any, file: str | None,
                     db: str | None = None) -> dict[str, Any]:
    """Rock keys of the VSI unit's ``material`` from the material database (``$VSIKIT_DB``),
    through :func:`vsikit.materials.use.stored_rock`: in the default energy convention (a
    legacy rock converted, with a warning) and checked against the unit's energy source
    (its ``friction``, ``bed_angle_deg`` or ``impact_energy_j_kg``): another source is
    refused unless the unit sets ``allow_energy_mismatch = true``; then it warns."""
    try:
        from vsikit.materials.use import stored_rock
    except ImportError:
        raise InputError("'material = NAME' needs the material database (vsikit.materials); "
                         "give f_mat, e0_min and alpha instead", file=file,
                         field=f"{name}.material") from None
    energy = _unit_energy(params)
    if energy is None and isinstance(allow, bool):  # a bad energy key: the unit names it
        allow = True
    rock = stored_rock(str(params["material"]), energy, db=db, allow_energy_mismatch=allow,
                       remedy="set the unit's friction/bed_angle_deg as calibrated, or "
                              "allow_energy_mismatch = true", warn=energy is not None,
                       field=f"{name}.material", file=file)
    from vsikit.breakage.params import MODEL_FIELDS

    return {"f_mat": rock.f_mat, "e0_min": rock.e0_min, "alpha": rock.alpha,
            "beta": tuple(rock.beta), **{k: getattr(rock, k) for k in MODEL_FIELDS}}


def _unit_energy(params: dict[str, Any]) -> Any:
    """The energy source of a VSI unit's keys; ``None`` (the default) when a key is bad
    (the unit's own checks then name it)."""
    from vsikit.vsi.energy import AnalyticEnergy, FixedEnergy
    from vsikit.vsi.kinematics import ExitKinematics

    try:
        energy = params.get("impact_energy_j_kg")
        given: dict[str, Any] = {k: float(params[k]) for k in ("friction", "bed_angle_deg")
                                 if k in params}
        return FixedEnergy(float(energy)) if energy is not None else AnalyticEnergy(
            ExitKinematics(**given))
    except (InputError, TypeError, ValueError):
        return None
