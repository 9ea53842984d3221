"""CSV import and export of the database (both engines: ``db_url``)."""

import pytest

from vsikit.errors import InputError
from vsikit.materials import MaterialDatabase, import_rocks_csv, read_rocks_csv, write_rocks_csv

HEADER = "name,rock_type,site,top_size_mm,f_mat,e0_min,alpha,provenance,fit_rms_pct\n"
GOOD = ("Site A granite,granite,Site A,16,1.4,18.0,0.9,calibrated,0.8\n"
        "Site B gneiss,gneiss,Site B,,0.8,19.5,0.92,estimated,\n")


def test_export_import_round_trip(db_url, new_db, tmp_path):
    out = tmp_path / "rocks.csv"
    with MaterialDatabase.open(db_url) as db:
        recs = db.list()
        write_rocks_csv(recs, out)
    with MaterialDatabase.open(new_db(), seed=False) as other:
        ids = import_rocks_csv(other, out)
        back = other.list()
    assert len(ids) == 19
    for a, b in zip(recs, back, strict=True):
        assert a.as_dict() == b.as_dict()   # ids 1..19 match too, times are kept


@pytest.mark.parametrize(("row", "line", "field", "message"), [
    ("Bad,granite,X,16,1.4,eighteen,0.9,calibrated,\n", 3, "e0_min", "not a number"),
    ("Bad,granite,X,16,-1.4,18,0.9,calibrated,\n", 3, "f_mat", ">= 0"),
    ("Bad,,X,16,1.4,18,0.9,calibrated,\n", 3, "rock_type", "empty"),
    ("Bad,granite,X,16,1.4,18,0.9,guessed,\n", 3, "provenance", "must be one of"),
    ("Bad,granite,X,-4,1.4,18,0.9,calibrated,\n", 3, "top_size_mm", "positive"),
    ("Bad,granite,X,16,1.4,,0.9,calibrated,\n", 3, "e0_min", "missing"),
    ("Site A granite,granite,X,16,1.4,18,0.9,calibrated,\n", 3, "name", "repeats row 2"),
])
def test_one_bad_row_imports_nothing_and_is_named(db_url, tmp_path, row, line, field,
                                                  message):
    path = tmp_path / "in.csv"
    rows = GOOD.splitlines(keepends=True)
    path.write_text(HEADER + rows[0] + row + rows[1])
    with MaterialDatabase.open(db_url) as db:
        with pytest.raises(InputError) as info:
            import_rocks_csv(db, path)
        assert len(db.list()) == 19
    err = info.value
    assert (err.file, err.row, err.field) == (str(path), line, field)
    assert message in str(err)
    assert f"row {line}, field '{field}'" in str(err)


def test_name_already_in_the_database_names_the_row(db_url, tmp_path):
    path = tmp_path / "in.csv"
    path.write_text(HEADER + GOOD + "\n"
                    "\"Granite, Tierp (11.2 mm)\",granite,Tierp,11.2,2,17,0.9,calibrated,\n")
    with MaterialDatabase.open(db_url) as db:
        with pytest.raises(InputError) as info:
            import_rocks_csv(db, path)
        assert len(db.list()) == 19
        assert info.value.row == 5 and info.value.field == "name"   # blank row 4 is skipped
        ids = import_rocks_csv(db, path, replace=True)
        assert ids[-1] == db.get("Granite, Tierp (11.2 mm)").id == 9
        assert db.get(9).f_mat == 2.0 and len(db.list()) == 21


def test_header_problems(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text("name,rock_type,f_mat,e0_min,alpha,colour\nA,granite,1,17,0.9,red\n")
    with pytest.raises(InputError, match="row 1, field 'colour': unknown column"):
        read_rocks_csv(path)
    path.write_text("name,rock_type,f_mat,e0_min\nA,granite,1,17\n")
    with pytest.raises(InputError, match="field 'alpha': missing column"):
        read_rocks_csv(path)
    path.write_text("name,rock_type,f_mat,e0_min,alpha\nA,granite,1,17\n")
    with pytest.raises(InputError, match="row 2: 4 values for 5 columns"):
        read_rocks_csv(path)
    with pytest.raises(InputError, match="file not found"):
        read_rocks_csv(tmp_path / "missing.csv")


def test_semicolons_quotes_and_defaults(tmp_path):
    path = tmp_path / "in.csv"
    path.write_text('\ufeffname;rock_type;f_mat;e0_min;alpha;notes\n'
                    'A;granite;1.0;17;0.9;x\n'
                    'B;gneiss;0.5;20;0.95;"two\nlines"\n', encoding="utf-8")
    a, b = read_rocks_csv(path)
    assert (a.name, a.f_mat, a.provenance, a.notes) == ("A", 1.0, "calibrated", "x")
    assert b.notes == "two\nlines"


def test_a_lognormal_rock_round_trips_through_csv(db_url, new_db, tmp_path):
    from vsikit.materials import RockRecord

    strength = {"e50_kj_kg": 3.2, "strength_sd": 0.55, "strength_size_exp": 0.7}
    out = tmp_path / "rocks.csv"
    with MaterialDatabase.open(db_url) as db:
        db.add(RockRecord(name="Log-normal granite", rock_type="granite", f_mat=1.0,
                          e0_min=15.0, alpha=0.9, strength=strength))
        write_rocks_csv([db.get("Log-normal granite")], out)
    assert '"{""e50_kj_kg"": 3.2' in out.read_text("utf-8")
    with MaterialDatabase.open(new_db(), seed=False) as other:
        import_rocks_csv(other, out)
        back = other.get("Log-normal granite")
    assert dict(back.strength) == strength
    assert back.params.selection == "lognormal" and back.params.strength_size_exp == 0.7
    # a bad strength cell names the field
    bad = tmp_path / "bad.csv"
    bad.write_text('name,rock_type,f_mat,e0_min,alpha,strength\n'
                   'X,granite,1,15,0.9,"{""e50_kj_kg"": 3, ""strength_sd"": 0}"\n', "utf-8")
    with pytest.raises(InputError) as info:
        read_rocks_csv(bad)
    assert info.value.field == "strength" and info.value.row == 2
