"""The sqlite3 path (vsikit.materials.sqlite_direct) and the SQLAlchemy path agree: the same
tables, the same rows, the same records and rock parameters, whichever created the file."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from sqlalchemy.dialects import sqlite as sqlite_dialect
from sqlalchemy.schema import CreateIndex, CreateTable

from vsikit.breakage.uncertainty import ParameterUncertainty
from vsikit.errors import InputError
from vsikit.materials import MaterialDatabase, RockRecord, rock_type_band
from vsikit.materials.rows import CURRENT_VERSION, SQLITE_DDL
from vsikit.materials.schema import Base
from vsikit.materials.sqlite_direct import read_records, shown_url, sqlite_file
from vsikit.materials.use import stored_record, stored_records, stored_rock, stored_rocks
from vsikit.psd import RosinRammler


def _url(path: Path) -> str:
    return f"sqlite:///{path}"


def _layout(path: Path) -> list[tuple[str, str, str, str]]:
    con = sqlite3.connect(path)
    try:
        return sorted(con.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"))
    finally:
        con.close()


def _rows(path: Path) -> list[dict[str, object]]:
    """Every stored value of ``rocks`` with its SQLite type, the times left out."""
    con = sqlite3.connect(path)
    try:
        cur = con.execute("SELECT * FROM rocks ORDER BY id")
        names = [d[0] for d in cur.description]
        types = con.execute("SELECT " + ", ".join(f"typeof({n})" for n in names)
                            + " FROM rocks ORDER BY id").fetchall()
        return [{n: (v, t) for n, v, t in zip(names, row, kinds, strict=True)
                 if n != "created_at"} for row, kinds in zip(cur.fetchall(), types, strict=True)]
    finally:
        con.close()


def _same(a: list[RockRecord], b: list[RockRecord]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert x.as_dict() == y.as_dict()          # every field, times and uncertainty too
        assert x.params == y.params and repr(x.params) == repr(y.params)
        assert x.params.as_dict() == y.params.as_dict()


def test_ddl_is_what_sqlalchemy_compiles_for_the_orm_tables():
    dialect = sqlite_dialect.dialect()
    compiled = set()
    for table in Base.metadata.sorted_tables:
        compiled.add(str(CreateTable(table).compile(dialect=dialect)).strip())
        compiled |= {str(CreateIndex(ix).compile(dialect=dialect)).strip() for ix in table.indexes}
    assert set(SQLITE_DDL) == compiled
    assert len(SQLITE_DDL) == len(compiled) == 4


def test_both_paths_create_the_same_tables_and_rows(tmp_path):
    by_orm, by_sqlite3 = tmp_path / "orm.sqlite", tmp_path / "direct.sqlite"
    MaterialDatabase.open(by_orm).close()
    assert read_records(_url(by_sqlite3)) is not None
    assert _layout(by_sqlite3) == _layout(by_orm)
    assert _rows(by_sqlite3) == _rows(by_orm)
    for path in (by_orm, by_sqlite3):
        con = sqlite3.connect(path)
        assert con.execute("PRAGMA journal_mode").fetchone() == ("wal",)
        assert con.execute("SELECT version, description FROM schema_version").fetchall() == \
            [(CURRENT_VERSION, "created")]
        con.close()


@pytest.mark.parametrize("creator", ["orm", "sqlite3"])
def test_every_bundled_row_reads_the_same_on_both_paths(tmp_path, creator):
    path = tmp_path / "rocks.sqlite"
    if creator == "orm":
        MaterialDatabase.open(path).close()
    direct = read_records(_url(path))            # sqlite3: reads, or creates and seeds
    with MaterialDatabase.open(path) as db:
        orm = db.list()
    assert direct is not None and len(direct) == 19
    _same(direct, orm)
    for rec in orm:   # what predict --material uses, by name and by id
        assert stored_rock(rec.name, db=str(path)) == stored_rock(str(rec.id), db=str(path))
        with MaterialDatabase.open(path) as db:
            assert stored_record(rec.name, str(path)).as_dict() == db.get(rec.name).as_dict()


def test_calibrated_records_with_every_model_read_the_same(tmp_path):
    path = tmp_path / "rocks.sqlite"
    unc = ParameterUncertainty(("f_mat", "alpha"), (0.1, 0.9), ((0.01, 0.0), (0.0, 1e-4)), 0.8)
    recs = [
        RockRecord(name="t10e fit", rock_type="granite", f_mat=1.2, e0_min=17.0, alpha=0.88,
                   top_size_mm=16.0, uncertainty=unc, progeny_model="t10e",
                   progeny_params={"t10_max": 0.5, "t10_rate": 2.0, "t10_shape": 0.8},
                   param_sources={"f_mat": "cuts", "alpha": "prior"}, flags="at-bound",
                   energy_source="table:statistic=mean,sha256=ab", fit_rms_pct=1.25,
                   notes="two\nlines", site="Ös"),
        RockRecord(name="legacy t10", rock_type="Basalt", f_mat=0.9, e0_min=21.5, alpha=0.9,
                   energy_convention="si-vtip2", energy_source="legacy", progeny_model="t10",
                   progeny_params={"t10_max": 0.3, "t10_rate_t_kwh": 1.0, "fine_slope": 0.6},
                   surface={"surface_rate_kg_kj": 0.01, "surface_size_ratio": 0.03,
                            "surface_slope": 0.5}),
    ]
    assert read_records(_url(path)) is not None             # created by sqlite3 ...
    with MaterialDatabase.open(path) as db:                  # ... written by SQLAlchemy
        assert db.add_many(recs) == [20, 21]
        orm = db.list()
    direct = read_records(_url(path))
    assert direct is not None and len(direct) == 21
    _same(direct, orm)
    assert direct[-2].uncertainty == unc and direct[-2].params.fitted_appearance == "t10e"


def test_other_databases_take_the_sqlalchemy_path(tmp_path, v1_file):
    assert read_records("sqlite://") is None
    assert read_records("postgresql://user@localhost/rocks") is None
    assert read_records(_url(tmp_path / "x.sqlite") + "?mode=ro&uri=true") is None
    assert not (tmp_path / "x.sqlite").exists()
    assert read_records(_url(v1_file)) is None              # older schema: migrated there
    assert stored_record("Basalt, Old quarry", str(v1_file)).f_mat == 0.9
    assert read_records(_url(v1_file)) is not None          # now current
    newer = tmp_path / "newer.sqlite"
    MaterialDatabase.open(newer).close()
    con = sqlite3.connect(newer)
    con.execute("INSERT INTO schema_version VALUES (99, NULL, 'future')")
    con.commit()
    con.close()
    assert read_records(_url(newer)) is None
    text = tmp_path / "notes.txt"
    text.write_text("not a database\n" * 100)
    assert read_records(_url(text)) is None
    assert text.read_text() == "not a database\n" * 100


def test_a_failed_seed_leaves_no_tables_and_the_next_use_seeds(tmp_path, monkeypatch):
    import vsikit.materials.sqlite_direct as direct

    path = tmp_path / "rocks.sqlite"

    def broken() -> list[RockRecord]:
        raise sqlite3.OperationalError("disk I/O error")

    monkeypatch.setattr(direct, "table3_records", broken)
    assert read_records(_url(path)) is None                 # the SQLAlchemy path answers
    assert _layout(path) == []                              # the transaction rolled back
    monkeypatch.undo()
    recs = read_records(_url(path))
    assert recs is not None and [r.id for r in recs] == list(range(1, 20))


def test_rock_type_bands_are_the_same_from_both_paths(tmp_path):
    path = tmp_path / "rocks.sqlite"
    feed = RosinRammler(8.0, 1.2).to_psd()
    rocks = stored_rocks(str(path))                          # sqlite3: creates and seeds
    with MaterialDatabase.open(path) as db:
        for kw in ({}, {"top_size_mm": 11.2}, {"top_size_mm": 16.0, "size_tolerance": 0.5},
                   {"include_flagged": True}):
            assert rock_type_band(rocks, "Granite", feed, 0.255, 70.0, **kw).as_dict() == \
                rock_type_band(db, "Granite", feed, 0.255, 70.0, **kw).as_dict()
        assert rocks.rock_types() == db.rock_types() and rocks.url == db.url
        for bad in ({"top_size_mm": -1.0}, {}):
            with pytest.raises(InputError) as direct:
                rock_type_band(rocks, "marble" if not bad else "granite", feed, 0.255, 70.0,
                               **bad)
            with pytest.raises(InputError) as orm:
                rock_type_band(db, "marble" if not bad else "granite", feed, 0.255, 70.0, **bad)
            assert str(direct.value) == str(orm.value)


def test_faults_give_the_sqlalchemy_paths_messages(tmp_path):
    path = tmp_path / "rocks.sqlite"
    with pytest.raises(InputError) as direct:
        stored_record("Diabse, Ubbarp (19 mm)", str(path))
    with MaterialDatabase.open(path) as db, pytest.raises(InputError) as orm:
        db.get("Diabse, Ubbarp (19 mm)")
    assert str(direct.value) == str(orm.value)
    assert "did you mean 'Diabase, Ubbarp (19 mm)'" in str(direct.value)


def test_url_file_matches_sqlalchemys_reading(tmp_path):
    from sqlalchemy.engine import make_url

    for name in ("rocks.sqlite", "a b/Ös rocks.sqlite", "x+y=z.sqlite"):
        url = _url(tmp_path / name)
        assert str(sqlite_file(url)) == make_url(url).database
    for name in ("a%20b.sqlite", "a#b.sqlite", "a?b.sqlite"):
        assert sqlite_file(_url(tmp_path / name)) is None


@pytest.mark.parametrize("name", ["rocks.sqlite", "Gävle rocks.sqlite", "a@b:c=d+e.sqlite",
                                  "[x]{y};&$'.sqlite"])
def test_records_and_shown_url_are_the_sqlalchemy_paths(tmp_path, name):
    path = tmp_path / "sub dir" / name
    recs, shown = stored_records(str(path))
    with MaterialDatabase.open(path) as db:
        assert shown == db.url == shown_url(_url(path))
        _same(recs, db.list())
    mem_recs, mem_shown = stored_records("sqlite://")   # the SQLAlchemy path's own answer
    assert len(mem_recs) == 19 and mem_shown == "sqlite://"


WORKER = textwrap.dedent("""
    import json, sys, time
    url, start_at, path = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    if path == "sqlalchemy":
        from vsikit.materials import MaterialDatabase
    else:
        from vsikit.materials.sqlite_direct import read_records
    while time.time() < start_at:
        time.sleep(0.001)
    if path == "sqlalchemy":
        with MaterialDatabase.open(url) as db:
            recs = db.list()
    else:
        recs = read_records(url)
    print(json.dumps(None if recs is None else [r.id for r in recs]))
    print(json.dumps("sqlalchemy" in sys.modules))
""")


@pytest.mark.parametrize("paths", [("sqlite3",) * 4, ("sqlite3", "sqlalchemy") * 2])
def test_processes_creating_one_new_file_at_once_seed_it_once(tmp_path, paths):
    path = tmp_path / "new" / "rocks.sqlite"
    start_at = time.time() + 2.0
    procs = [subprocess.Popen([sys.executable, "-c", WORKER, _url(path), str(start_at), which],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for which in paths]
    for p, which in zip(procs, paths, strict=True):
        out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
        ids, imported = (json.loads(line) for line in out.strip().splitlines()[-2:])
        assert ids == list(range(1, 20))
        assert imported is (which == "sqlalchemy")
    con = sqlite3.connect(path)
    assert con.execute("SELECT count(*) FROM rocks").fetchone() == (19,)
    assert con.execute("SELECT count(*) FROM schema_version").fetchone() == (1,)
    con.close()


def test_both_paths_read_a_lognormal_rock_alike(tmp_path):
    from vsikit.materials import RockRecord
    from vsikit.materials.use import stored_rock

    path = tmp_path / "m.sqlite"
    strength = {"e50_kj_kg": 3.1, "strength_sd": 0.5, "strength_size_exp": 0.8}
    with MaterialDatabase.open(path) as db:
        db.add(RockRecord(name="Log-normal granite", rock_type="granite", f_mat=1.0,
                          e0_min=15.0, alpha=0.9, strength=strength))
        by_orm = db.get("Log-normal granite")
    direct = {r.name: r for r in read_records(_url(path))}["Log-normal granite"]
    assert direct.as_dict() == by_orm.as_dict() and dict(direct.strength) == strength
    assert stored_rock("Log-normal granite", db=str(path)).selection == "lognormal"
