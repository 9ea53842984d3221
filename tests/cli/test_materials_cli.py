"""``vsikit materials list|show|add|import|export|delete``: round trips through the CLI, on
SQLite and on PostgreSQL (``db_url``, also ``$VSIKIT_DB``)."""

import json

from cli_runs import run

from vsikit.materials import CURRENT_VERSION
from vsikit.materials.engine import safe_url


def test_list_and_show(db_url):
    r = run("materials", "list", "--json")
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["count"] == 19 and out["database"] == safe_url(db_url)
    assert out["schema_version"] == CURRENT_VERSION
    r = run("materials", "list", "--rock-type", "granite", "--top-size-mm", 11.2, "--json")
    assert [x["site"] for x in json.loads(r.stdout)["rocks"]] == ["Tierp", "Gävle", "Gävle"]
    r = run("materials", "list")
    assert r.exit_code == 0 and "19 rock(s)" in r.stdout and "Källered" in r.stdout
    r = run("materials", "show", "Granite, Källered (16 mm)", "--json")
    rock = json.loads(r.stdout)["rock"]
    assert (rock["id"], rock["f_mat"], rock["provenance"]) == (13, 1.36, "published")
    r = run("materials", "show", 13)
    assert r.exit_code == 0 and "Källered" in r.stdout
    r = run("materials", "show", "nothing")
    assert r.exit_code == 2 and "'nothing'" in r.stderr


def test_add_then_show_then_delete(db_url):
    r = run("materials", "add", "--name", "Quarry X", "--rock-type", "granite", "--f-mat", 1.4,
            "--e0-min", 18, "--alpha", 0.9, "--top-size-mm", 16, "--beta", 0, 1.4, -0.8, 0.4,
            "--fit-rms-pct", 0.7, "--provenance", "calibrated", "--json")
    assert r.exit_code == 0, r.stderr
    added = json.loads(r.stdout)
    assert added["id"] == 20 and added["rock"]["beta"] == [0.0, 1.4, -0.8, 0.4]
    r = run("materials", "show", "Quarry X", "--json")
    assert json.loads(r.stdout)["rock"]["fit_rms_pct"] == 0.7
    r = run("materials", "add", "--name", "Quarry X", "--rock-type", "granite", "--fmat", 1.4,
            "--e0min", 18, "--alpha", 0.9)
    assert r.exit_code == 2 and "already exists" in r.stderr
    r = run("materials", "add", "--name", "Y", "--rock-type", "granite", "--fmat", -1,
            "--e0min", 18, "--alpha", 0.9)
    assert r.exit_code == 2 and "f_mat" in r.stderr
    r = run("materials", "delete", "Quarry X", "--json")
    assert r.exit_code == 0 and json.loads(r.stdout)["deleted"]["id"] == 20
    assert json.loads(run("materials", "list", "--json").stdout)["count"] == 19


def test_export_import_round_trip(tmp_path, db_url, new_db):
    out = tmp_path / "rocks.csv"
    r = run("materials", "export", out, "--rock-type", "gneiss", "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["exported"] == 3
    other = new_db()
    r = run("materials", "import", out, "--db", other, "--json")
    assert r.exit_code == 2 and "already exists" in r.stderr      # the other db is seeded too
    r = run("materials", "import", out, "--db", other, "--replace", "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["imported"] == 3
    text = out.read_text().replace("Gneiss, ", "Gneiss copy, ")
    out.write_text(text)
    r = run("materials", "import", out, "--db", other)
    assert r.exit_code == 0 and "imported 3 rock(s)" in r.stdout
    assert json.loads(run("materials", "list", "--db", other, "--json").stdout)["count"] == 22


def test_bad_import_names_row_and_field_and_imports_nothing(tmp_path, db_url):
    bad = tmp_path / "bad.csv"
    bad.write_text("name,rock_type,f_mat,e0_min,alpha\nA,granite,1,17,0.9\n"
                   "B,granite,1,17,zero point nine\nC,gneiss,1,18,0.9\n")
    r = run("materials", "import", bad)
    assert r.exit_code == 2
    assert "bad.csv, row 3, field 'alpha': not a number" in r.stderr
    assert json.loads(run("materials", "list", "--json").stdout)["count"] == 19


def test_unusable_database_is_a_clean_error(tmp_path):
    garbage = tmp_path / "garbage.sqlite"
    garbage.write_bytes(b"not sqlite" * 200)
    r = run("materials", "list", "--db", garbage)
    assert r.exit_code == 2 and "garbage.sqlite" in r.stderr and "Traceback" not in r.stderr


def test_list_shows_a_lognormal_rock_by_its_strength(db_url):
    from vsikit.materials import MaterialDatabase, RockRecord

    with MaterialDatabase.open(db_url) as db:
        db.add(RockRecord(name="Log-normal granite", rock_type="granite", f_mat=1.45,
                          e0_min=18.6, alpha=0.91, strength={
                              "e50_kj_kg": 3.1, "strength_sd": 0.5,
                              "strength_size_exp": 0.8}))
    r = run("materials", "list")
    assert r.exit_code == 0, r.stderr
    line = next(ln for ln in r.stdout.splitlines() if "Log-normal granite" in ln)
    assert "log-normal strength: E50 3.1 kJ/kg at 10 mm, sigma 0.5" in line
    assert "1.45" not in line and "18.6" not in line  # Eq. 1's unused values are not shown
