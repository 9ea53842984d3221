"""Contract: every app endpoint with a CLI twin answers what the CLI's ``--json`` answers.

Each test runs the endpoint (FastAPI TestClient) and the command (in process) on the same
inputs (the app's workspace files) and the same material database, and compares the two
JSON objects key by key: the same keys, the same text, numbers equal to 1e-9 relative.
The only keys allowed to differ are named in :data:`DIFFER` with the reason.

Endpoints and their twins:

* ``POST /api/calibrate/run`` (job) - ``vsikit calibrate --json`` (also ``--selection
  lognormal --appearance vsi``)
* ``POST /api/calibrate/save`` - ``vsikit calibrate --save [--force] --json`` (``saved``)
* ``POST /api/vsi/predict`` - ``vsikit predict --json`` (also ``--lognormal`` and
  ``--progeny``)
* ``POST /api/materials/compare`` - ``vsikit materials compare --json``
* ``POST /api/plant/solve`` - ``vsikit plant run --json``
* ``POST /api/optimize/run`` (job) - ``vsikit optimize --pareto --json`` and ``vsikit sweep
  --json`` (its ``sweep`` rows)
* ``POST /api/survey/reconcile`` - ``vsikit survey reconcile --json``
* ``POST /api/survey/fit`` (job) - ``vsikit survey fit --json`` (and ``--out``)
* ``GET /api/materials`` - ``vsikit materials list --json``
* ``GET /api/materials/rock`` - ``vsikit materials show --json``
* ``POST /api/dem/analyze`` - ``vsikit dem analyze --json`` (on a run the app made; slow,
  needs LIGGGHTS)

:data:`ENDPOINTS` lists them; :func:`test_every_twin_endpoint_is_covered` checks that the
app has each and that every API route is either one of them or named in :data:`NO_TWIN`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from fastapi.testclient import TestClient
from typer.testing import CliRunner

from vsikit.cli.main import app as cli

REPO = Path(__file__).resolve().parents[2]
DIABASE = REPO / "examples/sites/diabase_one_feed"
#: File-dialog order: the products sort before the feed.
DIALOG_ORDER = ("product_69.csv", "product_74.csv", "product_79.csv", "feed.csv")
SPEEDS = {"product_69.csv": 69, "product_74.csv": 74, "product_79.csv": 79}
#: Keys whose values differ between the two by nature: timing, and the site file's path
#: (the app names the workspace path, the CLI the path it was given).
DIFFER = {"elapsed_s", "site_file", "solve_time_s", "plant_file"}
#: (method, route) of the endpoints with a CLI twin; each has a test below.
ENDPOINTS = {("POST", "/api/calibrate/run"), ("POST", "/api/calibrate/save"),
             ("POST", "/api/vsi/predict"), ("POST", "/api/materials/compare"),
             ("POST", "/api/plant/solve"), ("POST", "/api/optimize/run"),
             ("POST", "/api/survey/reconcile"), ("POST", "/api/survey/fit"),
             ("GET", "/api/materials"), ("GET", "/api/materials/rock"),
             ("POST", "/api/dem/analyze")}
#: API routes with no command of their own: page helpers (forms, drawings, file lists,
#: uploads, downloads of the same numbers) and the jobs and DEM pages' background runs
#: (``vsikit dem build`` and ``run`` write a run folder; the analysis of the app's run is
#: compared with ``vsikit dem analyze``).
NO_TWIN = {"/api/calibrate/guess", "/api/calibrate/upload", "/api/calibrate/models",
           "/api/plant/list",
           "/api/plant/open", "/api/plant/model", "/api/plant/edit", "/api/plant/view",
           "/api/plant/streams.{fmt}", "/api/plant/save", "/api/feeds", "/api/specs",
           "/api/spec", "/api/whatif/figures", "/api/optimize/apply", "/api/optimize/cases",
           "/api/dem/cases", "/api/dem/runs", "/api/dem/start", "/api/jobs",
           "/api/jobs/{job_id}", "/api/jobs/{job_id}/cancel", "/api/survey/list",
           "/api/workspace", "/api/workspace/{path}"}
runner = CliRunner()


def same(app: Any, cli_out: Any, where: str = "") -> None:
    """Key by key: equal key sets, equal text, numbers to 1e-9 relative."""
    if isinstance(cli_out, dict):
        assert isinstance(app, dict), where
        assert set(app) == set(cli_out), f"{where}: keys differ: " \
            f"{sorted(set(app) ^ set(cli_out))}"
        for k in cli_out:
            if k not in DIFFER:
                same(app[k], cli_out[k], f"{where}.{k}")
    elif isinstance(cli_out, list):
        assert isinstance(app, list) and len(app) == len(cli_out), f"{where}: lengths differ"
        for i, (a, b) in enumerate(zip(app, cli_out, strict=True)):
            same(a, b, f"{where}[{i}]")
    elif isinstance(cli_out, bool) or cli_out is None or isinstance(cli_out, str):
        assert app == cli_out, f"{where}: {app!r} != {cli_out!r}"
    else:
        assert isinstance(app, int | float) and not isinstance(app, bool), where
        assert math.isclose(app, cli_out, rel_tol=1e-9, abs_tol=1e-12), \
            f"{where}: {app!r} != {cli_out!r}"


def ws(client: TestClient) -> Path:
    return Path(client.app.state.ctx.workspace.root)  # type: ignore[attr-defined]


def db(client: TestClient) -> str:
    return str(client.app.state.ctx.db_url)  # type: ignore[attr-defined]


def run_cli(*args: Any, code: int = 0, env: dict[str, str] | None = None) -> Any:
    res = runner.invoke(cli, [str(a) for a in args], env=env)
    assert res.exit_code == code, res.output
    return json.loads(res.stdout) if code == 0 else res


def finish(client: TestClient, job: dict[str, Any]) -> dict[str, Any]:
    client.app.state.ctx.jobs.wait(job["id"], 180)  # type: ignore[attr-defined]
    out = client.get(f"/api/jobs/{job['id']}").json()
    assert out["state"] == "done", out["error"]
    return dict(out)


def upload_diabase(client: TestClient, name: str = "Contract quarry") -> dict[str, Any]:
    files = [("files", (n, (DIABASE / n).read_bytes())) for n in DIALOG_ORDER]
    r = client.post("/api/calibrate/upload", files=files, data={
        "site_name": name, "rock_type": "diabase", "rotor_radius_m": "0.255",
        "feed": "feed.csv", "tip_speeds_m_s": json.dumps(SPEEDS)})
    assert r.status_code == 200, r.text
    return dict(r.json())


def test_calibrate_run_is_calibrate_json(client: TestClient) -> None:
    site = upload_diabase(client)
    assert site["feed_file"] == "feed.csv" and site["coarser_products"] == []
    app = finish(client, client.post("/api/calibrate/run", json={
        "site_file": site["site_file"]}).json())["result"]
    out = run_cli("calibrate", ws(client) / site["site_file"], "--db", db(client), "--json")
    same(app, out)
    assert app["site_file"] == site["site_file"]
    # without a choice both fit the command's default models, which the page pre-selects
    models = client.get("/api/calibrate/models").json()
    assert (app["appearance"], app["selection"]) == (models["default_appearance"],
                                                     models["default_selection"])
    # the fit uses the rock type's prior from the app's database (the app used to fit
    # without one, whatever the database held)
    assert app["prior"].startswith("prior from 1 diabase rocks of " + "sqlite:///" + db(client))
    sources = {d["source"] for d in app["determination"].values()}
    assert "cuts" in sources and sources <= {"cuts", "cuts and prior", "prior"}, sources
    # the fines error (%-points) beside P20/P50/P80 on every validation row
    for row in app["validation"]:
        assert {"P20_error_pct", "P50_error_pct", "P80_error_pct"} <= set(row)
        assert row["filler_error_pct_pt"] == pytest.approx(
            row["filler_pct_pred"] - row["filler_pct_meas"], abs=1e-12)
        assert 0.0 < row["filler_pct_meas"] < 20.0


def test_calibrate_save_refused_then_forced_as_the_cli(client: TestClient) -> None:
    site = upload_diabase(client, "Contract no prior")
    path = ws(client) / site["site_file"]
    eq1 = ("--selection", "eq1", "--appearance", "cubic")  # the thesis models, whichever
    app = finish(client, client.post("/api/calibrate/run", json={  # is the default
        "site_file": site["site_file"], "prior": False, "selection": "eq1",
        "appearance": "cubic"}).json())["result"]
    # plain least squares on three cuts: parameters at their bounds (and undetermined)
    bound = app["at_bound"]
    loose = [p for p in app["poorly_determined"] if p not in bound]
    assert bound and "at-bound" in app["flags"]
    job_id = client.app.state.ctx.jobs.list("calibrate")[0].id  # type: ignore[attr-defined]
    refused = client.post("/api/calibrate/save", json={"job_id": job_id})
    assert refused.status_code == 400
    res = run_cli("calibrate", path, "--db", db(client), *eq1, "--no-prior", "--save", code=2)
    assert refused.json()["error"] in res.stderr  # the same sentence, naming each one
    error = refused.json()["error"]
    assert error.startswith(f"field '{bound[0]}': not saved: {bound[0]} sits at a bound")
    assert all(f"{p} sits at a bound" in error for p in bound)
    assert all(f"{p} has a relative standard error above 100 %" in error for p in loose)
    saved = client.post("/api/calibrate/save", json={"job_id": job_id, "force": True,
                                                     "name": "Forced in the app"}).json()
    out = run_cli("calibrate", path, "--db", db(client), *eq1, "--no-prior", "--save",
                  "--force", "--name", "Forced on the command line", "--json")
    same(app, {k: v for k, v in out.items() if k != "saved"})
    assert saved["flags"] == out["saved"]["flags"] == app["flags"]
    from vsikit.materials import MaterialDatabase

    with MaterialDatabase.open(db(client)) as mdb:
        a, b = mdb.get(saved["id"]).as_dict(), mdb.get(out["saved"]["id"]).as_dict()
    for k in ("f_mat", "e0_min", "alpha", "beta", "flags", "energy_source",
              "energy_convention", "uncertainty", "fit_rms_pct", "site", "top_size_mm"):
        same(a[k], b[k], k)


def test_lognormal_vsi_calibration_and_its_save_are_the_clis(client: TestClient) -> None:
    """--selection lognormal --appearance vsi: the same fit, and the same stored record
    (its log-normal strength, progeny and surface breakage, parameter sources, flags)."""
    site = upload_diabase(client, "Contract lognormal")
    models = {"selection": "lognormal", "appearance": "vsi"}
    app = finish(client, client.post("/api/calibrate/run", json={
        "site_file": site["site_file"], **models}).json())["result"]
    job_id = client.app.state.ctx.jobs.list("calibrate")[0].id  # type: ignore[attr-defined]
    out = run_cli("calibrate", ws(client) / site["site_file"], "--db", db(client),
                  "--selection", "lognormal", "--appearance", "vsi", "--save", "--force",
                  "--name", "Lognormal on the command line", "--json")
    same(app, {k: v for k, v in out.items() if k != "saved"})
    assert (app["selection"], app["appearance"]) == ("lognormal", "vsi")
    strength = app["params"]["strength"]
    assert set(strength) == {"e50_kj_kg", "strength_sd", "strength_size_exp"}
    assert {"e50_kj_kg", "strength_sd", "strength_size_exp"} <= set(app["determination"])
    saved = client.post("/api/calibrate/save", json={"job_id": job_id, "force": True,
                                                     "name": "Lognormal in the app"}).json()
    assert saved["flags"] == out["saved"]["flags"]
    from vsikit.materials import MaterialDatabase

    with MaterialDatabase.open(db(client)) as mdb:
        a, b = mdb.get(saved["id"]).as_dict(), mdb.get(out["saved"]["id"]).as_dict()
    for k in ("strength", "progeny_model", "progeny_params", "surface", "param_sources",
              "flags", "energy_source", "uncertainty", "fit_rms_pct"):
        same(a[k], b[k], k)
    same(a["strength"], strength, "strength")  # the fitted values, not Eq. 1's placeholders
    # the saved rock predicts as the fit did: the app's what-if of it on the site's feed is
    # the fit's held-out 74 m/s curve, and the command's prediction
    feed = str(Path(site["site_file"]).parent / site["feed_file"])
    pred = client.post("/api/vsi/predict", json={"feed": feed, "rotor_radius_m": 0.255,
                                                 "tip_speed_m_s": 74,
                                                 "material": str(saved["id"])})
    assert pred.status_code == 200, pred.text
    (cut,) = [c for c in app["curves"] if c["tip_speed_m_s"] == 74]
    assert pred.json()["sieves_mm"] == cut["sieves_mm"]
    assert max(abs(a - b) for a, b in zip(pred.json()["passing_pct"], cut["predicted_pct"],
                                          strict=True)) < 1e-9
    same(pred.json(), run_cli("predict", "--feed", ws(client) / feed, "--rotor-radius-m",
                              0.255, "--tip-speed-m-s", 74, "--db", db(client),
                              "--material", saved["id"], "--json"))


def test_coarser_product_refused_by_both_and_forced(client: TestClient) -> None:
    """The feed taken by upload order (cut_69 as the feed) makes the real feed the 79 m/s
    product: both front ends refuse it, naming the cut and the sieves."""
    files = [("files", (n, (DIABASE / n).read_bytes())) for n in DIALOG_ORDER]
    r = client.post("/api/calibrate/upload", files=files, data={
        "site_name": "Wrong feed", "rock_type": "diabase", "rotor_radius_m": "0.255",
        "feed": "product_69.csv", "tip_speeds_m_s": json.dumps(
            {"product_74.csv": 69, "product_79.csv": 74, "feed.csv": 79})})
    assert r.status_code == 200, r.text
    (bad,) = r.json()["coarser_products"]
    assert bad["tip_speed_m_s"] == 79.0 and bad["max_shortfall_pct"] > 20
    app = client.post("/api/calibrate/run", json={"site_file": r.json()["site_file"]})
    assert app.status_code == 400
    res = run_cli("calibrate", ws(client) / r.json()["site_file"], "--db", db(client),
                  code=2)
    message = app.json()["message"]
    assert message.startswith("cut 79 m/s: product coarser than its feed at ")
    assert message in res.stderr and res.stderr.count("\n") == 1
    sieves = ", ".join(f"{s:g}" for s in bad["sieves_mm"])
    assert f"at {sieves} mm" in message


FEED = "examples/feeds/feed_0_16.csv"


@pytest.mark.parametrize("body, args", [
    ({"f_mat": 1.36, "e0_min": 15.45, "alpha": 0.85, "feed_rate_tph": 150},
     ["--f-mat", 1.36, "--e0-min", 15.45, "--alpha", 0.85, "--feed-rate-tph", 150]),
    ({"material": "6", "cascade_pct": 10}, ["--material", 6, "--cascade-pct", 10]),
    ({"material": "Granite, Källered (16 mm)", "friction": 0.4, "allow_energy_mismatch": True},
     ["--material", "Granite, Källered (16 mm)", "--friction", 0.4,
      "--allow-energy-mismatch"]),
    ({"e50_kj_kg": 3.0, "strength_sd": 0.5, "strength_size_exp": 0.8, "progeny": "t10"},
     ["--lognormal", 3.0, 0.5, 0.8, "--progeny", "t10"]),
    ({"e50_kj_kg": 2.0, "strength_sd": 0.9, "strength_size_exp": 0.4},
     ["--lognormal", 2.0, 0.9, 0.4]),
    ({"f_mat": 1.36, "e0_min": 15.45, "alpha": 0.85, "progeny": "t10"},
     ["--f-mat", 1.36, "--e0-min", 15.45, "--alpha", 0.85, "--progeny", "t10"]),
], ids=["explicit", "material-warned", "energy-mismatch", "lognormal-t10", "lognormal-cubic",
        "eq1-t10"])
def test_predict_is_predict_json(client: TestClient, body: dict[str, Any],
                                 args: list[Any]) -> None:
    r = client.post("/api/vsi/predict", json={"feed": FEED, "rotor_radius_m": 0.255,
                                              "tip_speed_m_s": 70, **body})
    assert r.status_code == 200, r.text
    out = run_cli("predict", "--feed", ws(client) / FEED, "--rotor-radius-m", 0.255,
                  "--tip-speed-m-s", 70, "--db", db(client), *args, "--json")
    same(r.json(), out)
    if body.get("material") == "6":  # the record's flags and the model's top-size warning
        shown = run_cli("materials", "show", 6, "--db", db(client), "--json")
        assert out["rock_flags"] == shown["rock"]["flags"]
        assert out["rock_flags"] == []  # Össjö 4 mm breaks by surface breakage: no flag
        assert "calibrated on feeds up to 4 mm" in out["warnings"][0]["message"]


def test_compare_is_materials_compare_json(client: TestClient) -> None:
    r = client.post("/api/materials/compare", json={"ids": [6, 19], "feed": FEED,
                                                    "tip_speed_m_s": 60})
    assert r.status_code == 200, r.text
    out = run_cli("materials", "compare", 6, 19, "--feed", ws(client) / FEED,
                  "--tip-speed-m-s", 60, "--db", db(client), "--json")
    same(r.json(), out)
    gneiss, quartzite = r.json()["rocks"]
    # what Compare used to drop: the model's warning and the rock's flags
    assert gneiss["rock_flags"] == []  # the 4 mm rows carry no flag since issue 19
    assert "calibrated on feeds up to 4 mm" in gneiss["warnings"][0]["message"]
    assert quartzite["rock_flags"] == ["duplicate"]  # Table 3's repeated row


FIXED_ROCK_PLANT = "\n".join([
    'connections = ["feed.out -> vsi.feed", "vsi.product -> stock.feed"]',
    "[plant]", 'name = "Fixed rock plant"',
    "[units.feed]", 'type = "feed"', "rate_tph = 100.0", "x63_mm = 8.0", "rr_n = 1.5",
    "[units.vsi]", 'type = "vsi"', "rotor_radius_m = 0.255", "tip_speed_m_s = 70.0",
    'material = "Fixed rock"', "allow_energy_mismatch = true",
    "[units.stock]", 'type = "stockpile"', ""])


@pytest.mark.parametrize("plant", ["examples/plants/vsi_sand_plant.toml", "fixed_rock.toml"])
def test_plant_solve_is_plant_run_json(client: TestClient, plant: str) -> None:
    from vsikit.materials import MaterialDatabase, RockRecord

    with MaterialDatabase.open(db(client)) as mdb:
        mdb.add(RockRecord(name="Fixed rock", rock_type="granite", f_mat=1.4, e0_min=18.0,
                           alpha=0.9, energy_source="fixed:energy_j_kg=100"))
    path = ws(client) / plant
    if plant == "fixed_rock.toml":
        path.write_text(FIXED_ROCK_PLANT, encoding="utf-8")
    r = client.post("/api/plant/solve", params={"path": plant},
                    content=path.read_text(encoding="utf-8").encode())
    assert r.status_code == 200, r.text
    out = run_cli("plant", "run", path, "--json", env={"VSIKIT_DB": db(client)})
    same(r.json(), out)
    if plant == "fixed_rock.toml":  # the reading warning is in both answers
        assert any(w.startswith("Fixed rock: rock calibrated under energy source fixed")
                   for w in out["warnings"])


SAND = "examples/plants/vsi_sand_plant.toml"
SPEC = "examples/specs/sand_0_4.toml"


def test_optimise_and_sweep_are_optimize_and_sweep_json(client: TestClient) -> None:
    vary = "vsi.tip_speed_m_s=45:85:9"
    job = finish(client, client.post("/api/optimize/run", json={
        "case": SAND, "spec": SPEC, "vary": [vary]}).json())["result"]
    out = run_cli("optimize", ws(client) / SAND, "--spec", ws(client) / SPEC, "--vary", vary,
                  "--pareto", "--json", env={"VSIKIT_DB": db(client)})
    assert job["optimization"]["case"] == SAND
    same(job["optimization"], {**out, "case": SAND})
    swept = run_cli("sweep", ws(client) / SAND, "--spec", ws(client) / SPEC, "--vary", vary,
                    "--json", env={"VSIKIT_DB": db(client)})
    split = job["sweep"]
    rows = [dict(zip(split["columns"], r, strict=True)) for r in split["data"]]
    same(rows, swept["rows"])
    assert "kwh_per_t_product" in split["columns"] and len(rows) == 9


SURVEY = "examples/surveys/vsi_sand_survey.toml"
GROSS = "examples/surveys/vsi_sand_survey_gross_error.toml"


@pytest.mark.parametrize("survey, body, args", [
    (SURVEY, {}, []),
    (GROSS, {"drop_flagged": True}, ["--drop-flagged"]),
], ids=["sand", "gross-error-dropped"])
def test_survey_reconcile_is_survey_reconcile_json(client: TestClient, survey: str,
                                                   body: dict[str, Any],
                                                   args: list[str]) -> None:
    r = client.post("/api/survey/reconcile", json={"survey": survey, **body})
    assert r.status_code == 200, r.text
    out = run_cli("survey", "reconcile", ws(client) / survey, *args, "--json",
                  env={"VSIKIT_DB": db(client)})
    same(r.json(), out)
    assert out["balanced"] is True and out["max_node_imbalance"] < 1e-9
    if body:  # the gross error is found and left out by both
        assert out["flagged"]
    assert survey in client.get("/api/survey/list").json()["surveys"]


def test_survey_fit_is_survey_fit_json(client: TestClient) -> None:
    job = client.post("/api/survey/fit", json={"survey": SURVEY, "units": ["screen", "vsi"],
                                               "out": "fitted/sand.toml"}).json()
    app = finish(client, job)["result"]
    res = runner.invoke(cli, ["survey", "fit", str(ws(client) / SURVEY), "--unit", "screen",
                              "--unit", "vsi", "--out", str(ws(client) / "fitted/cli.toml"),
                              "--json"], env={"VSIKIT_DB": db(client)})
    out = json.loads(res.stdout)
    # exit 3 when the fitted plant misfits the survey: the app says so in `check`
    assert res.exit_code == (0 if out["check"]["consistent"] else 3), res.output
    same(app, out)
    assert app["plant_file"] == "fitted/sand.toml"
    assert set(out["units"]) == {"screen", "vsi"}
    assert (ws(client) / "fitted/sand.toml").read_text(encoding="utf-8") == \
        (ws(client) / "fitted/cli.toml").read_text(encoding="utf-8")


def test_survey_outside_the_workspace_is_refused(client: TestClient) -> None:
    (ws(client) / "bad.toml").write_text('[survey]\nplant = "../../etc/plant.toml"\n',
                                         encoding="utf-8")
    r = client.post("/api/survey/reconcile", json={"survey": "bad.toml"})
    assert r.status_code == 400 and r.json()["field"] == "survey.plant", r.text


@pytest.mark.parametrize("params, args", [
    ({}, []), ({"rock_type": "Granite"}, ["--rock-type", "Granite"]),
    ({"rock_type": "granite", "top_size_mm": 16}, ["--rock-type", "granite",
                                                   "--top-size-mm", 16]),
], ids=["all", "granite", "granite-16mm"])
def test_materials_list_is_materials_list_json(client: TestClient, params: dict[str, Any],
                                               args: list[Any]) -> None:
    r = client.get("/api/materials", params=params)
    assert r.status_code == 200, r.text
    out = run_cli("materials", "list", *args, "--db", db(client), "--json")
    same(r.json(), out)
    assert out["count"] == len(out["rocks"]) > 0
    if params:  # the filter is the CLI's: case-insensitive type, size within 25 %
        assert {x["rock_type"].lower() for x in out["rocks"]} == {"granite"}


@pytest.mark.parametrize("key", ["13", "Granite, Källered (16 mm)"])
def test_materials_show_is_materials_show_json(client: TestClient, key: str) -> None:
    r = client.get("/api/materials/rock", params={"name_or_id": key})
    assert r.status_code == 200, r.text
    same(r.json(), run_cli("materials", "show", key, "--db", db(client), "--json"))
    missing = client.get("/api/materials/rock", params={"name_or_id": "No such rock"})
    res = run_cli("materials", "show", "No such rock", "--db", db(client), code=2)
    assert missing.status_code == 400 and missing.json()["message"] in res.stderr


def test_every_twin_endpoint_is_covered(client: TestClient) -> None:
    paths = client.get("/openapi.json").json()["paths"]
    routes = {(m.upper(), p) for p, ops in paths.items() if p.startswith("/api/")
              for m in ops}
    assert ENDPOINTS <= routes
    untested = {p for _, p in routes} - {p for _, p in ENDPOINTS} - NO_TWIN
    assert not untested, f"API routes neither contract-tested nor named in NO_TWIN: " \
        f"{sorted(untested)}"


@pytest.mark.slow
@pytest.mark.skipif(not Path("/usr/bin/liggghts").exists(), reason="LIGGGHTS not installed")
def test_dem_analyze_of_the_apps_run_is_dem_analyze_json(client: TestClient,
                                                         tmp_path: Path) -> None:
    """The app builds and runs the tiny case (about 30 s of engine time) through
    vsikit.jobs.dem; its analysis and the command's on that run folder agree."""
    job = client.post("/api/dem/start", json={"case": "examples/dem/tiny_ci.toml"}).json()
    client.app.state.ctx.jobs.wait(job["id"], 400)  # type: ignore[attr-defined]
    done = client.get(f"/api/jobs/{job['id']}").json()
    assert done["state"] == "done", done["error"]
    assert done["result"]["status"] == "complete" and done["result"]["steps"] == 30159
    r = client.post("/api/dem/analyze", json={"run": "tiny_ci"})
    assert r.status_code == 200, r.text
    out = run_cli("dem", "analyze", ws(client) / "dem_runs/tiny_ci", "--out",
                  tmp_path / "plots", "--json")
    app = r.json()
    assert [Path(p).name for p in app.pop("plots")] == \
        [Path(p).name for p in out.pop("plots")]
    same(app, out)
    assert out["particles"] == 200 and out["events"] > 0
