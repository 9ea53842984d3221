"""End to end in headless Chromium: the pages as a process engineer uses them.

With VSIKIT_SCREENSHOTS=1 (scripts/app_screenshots.py) these tests also write the
screenshots of docs/app.md (docs/img/app_*.png); a plain test run writes nothing.
"""

from __future__ import annotations

import io
import json
import tomllib
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from typer.testing import CliRunner

from vsikit.cli.main import app as cli
from vsikit.plant import load_flowsheet, solve

pytestmark = pytest.mark.browser
REPO = Path(__file__).resolve().parents[2]
SAND = "examples/plants/vsi_sand_plant.toml"


def open_sand_plant(page: Any, url: str) -> None:
    page.goto(url + "/")
    page.select_option("#plant-select", SAND)
    page.click("#open-btn")
    page.wait_for_selector('#diagram g.unit[data-unit="vsi"]')


def sand_tph_on_page(page: Any) -> float:
    page.click("#solve-btn")
    page.wait_for_selector('#products-table tr[data-product="sand_0_4"]')
    return float(page.inner_text('#products-table tr[data-product="sand_0_4"] td.tph'))


def test_edit_tip_speed_and_solve_changes_sand(page: Any, live_server: dict[str, Any],
                                               screenshot: Any) -> None:
    open_sand_plant(page, live_server["url"])
    before = sand_tph_on_page(page)
    page.click('#diagram g.unit[data-unit="vsi"]')
    field = page.locator('#unit-form input[name="tip_speed_m_s"]')
    assert float(field.input_value()) == 70.0
    assert "range [20, 150]" in page.inner_text("#unit-form")
    field.fill("40")
    page.click("#apply-btn")
    page.wait_for_function("document.querySelector('#products-table') === null")
    after = sand_tph_on_page(page)
    fs = load_flowsheet(REPO / SAND)
    ref40 = solve(fs.with_settings({"vsi.tip_speed_m_s": 40.0})).products["sand_0_4"].tph
    ref70 = solve(fs).products["sand_0_4"].tph
    assert before == pytest.approx(ref70, abs=0.006)
    assert after == pytest.approx(ref40, abs=0.006)
    assert abs(after - before) > 1.0  # a slower rotor makes clearly less sand
    page.click('#diagram g.unit[data-unit="vsi"]')
    screenshot(page, "plants")


def test_out_of_range_value_shows_cli_message_next_to_field(
        page: Any, live_server: dict[str, Any]) -> None:
    open_sand_plant(page, live_server["url"])
    page.click('#diagram g.unit[data-unit="vsi"]')
    page.fill('#unit-form input[name="tip_speed_m_s"]', "200")
    page.click("#apply-btn")
    err = page.wait_for_selector('#unit-form .err[data-field="tip_speed_m_s"]')
    message = ("200 m/s is outside the plausible range 20 - 150 m/s (VSIs run at 35 - 90 m/s; "
               "below 20 m/s a rotor throws rock without crushing it (an rpm or unit mistake); "
               "rotor steels and wear parts are not built for more than about 120 m/s)")
    assert err.inner_text() == message
    res = CliRunner().invoke(cli, ["plant", "run", str(REPO / SAND), "--set",
                                   "vsi.tip_speed_m_s=200"])
    # the same message; the CLI names its option, the page its field
    assert res.exit_code == 2 and f"option '--set vsi.tip_speed_m_s': {message}" in res.output


def test_download_stream_table_equals_cli_json(page: Any, live_server: dict[str, Any],
                                               stream_table_matches: Any) -> None:
    open_sand_plant(page, live_server["url"])
    with page.expect_download() as info:
        page.click("#csv-btn")
    frame = pd.read_csv(io.BytesIO(Path(info.value.path()).read_bytes()))
    res = CliRunner().invoke(cli, ["plant", "run", str(REPO / SAND), "--json"])
    stream_table_matches(frame, json.loads(res.stdout))


def test_add_connect_and_remove_a_unit(page: Any, live_server: dict[str, Any]) -> None:
    open_sand_plant(page, live_server["url"])
    page.fill("#new-unit-name", "fines_pile")
    page.select_option("#new-unit-type", "stockpile")
    page.click("#add-unit-btn")
    page.wait_for_selector('#diagram g.unit[data-unit="fines_pile"]')
    page.click('#diagram g.unit[data-unit="fines_pile"]')
    page.click("#remove-unit-btn")
    page.wait_for_function(
        "document.querySelector('#diagram g.unit[data-unit=\"fines_pile\"]') === null")
    text = page.input_value("#toml")
    assert tomllib.loads(text) == tomllib.loads((REPO / SAND).read_text(encoding="utf-8"))


def predict_p80(live_server: dict[str, Any], tip_speed_m_s: float) -> float:
    """P80 (mm) the API predicts for the what-if page's default rock and feed."""
    import httpx

    with httpx.Client(base_url=live_server["url"]) as c:
        rocks = c.get("/api/materials").json()["rocks"]
        rock = next(r for r in rocks if r["name"].startswith("Granite, Källered (16"))
        r = c.post("/api/vsi/predict", json={  # the record itself, as the page sends it
            "feed": "examples/feeds/feed_0_16.csv", "rotor_radius_m": 0.255,
            "tip_speed_m_s": tip_speed_m_s, "material": str(rock["id"]),
            "allow_energy_mismatch": False, "feed_rate_tph": 150})
    return float(r.json()["P80_mm"])


def test_whatif_slider_moves_p80(page: Any, live_server: dict[str, Any],
                                 screenshot: Any) -> None:
    page.goto(live_server["url"] + "/whatif")
    page.wait_for_function("document.getElementById('p80').textContent !== '–'")
    p80_70 = float(page.inner_text("#p80"))
    page.fill("#tip-speed", "32")
    page.wait_for_function("document.getElementById('status').textContent"
                           ".startsWith('predicted at 32 m/s')")
    p80_32 = float(page.inner_text("#p80"))
    ref = predict_p80(live_server, 32.0)
    assert p80_32 == pytest.approx(ref, abs=6e-4)
    assert p80_32 > p80_70 + 0.2  # a slower rotor, a coarser product
    assert float(page.inner_text("#kwh")) > 0
    ticks = page.eval_on_selector_all(".xtick text", "els => els.map(e => e.textContent)")
    assert "0.063" in ticks and "31.5" in ticks
    screenshot(page, "whatif")


def test_whatif_shows_the_band_of_a_calibrated_rock(page: Any,
                                                    live_server: dict[str, Any]) -> None:
    import math

    from vsikit.breakage.uncertainty import ParameterUncertainty
    from vsikit.materials import MaterialDatabase, RockRecord

    unc = ParameterUncertainty(("f_mat", "e0_min", "alpha"), (math.log(1.2), math.log(17.0),
                                                             0.88),
                               ((0.01, 0.0, 0.0), (0.0, 0.01, 0.0), (0.0, 0.0, 1e-4)), 0.8)
    db_url = live_server["app"].state.ctx.db_url
    with MaterialDatabase.open(db_url) as db:
        rock_id = db.add(RockRecord(name="Granite, band test (calibrated)", rock_type="Granite",
                                    f_mat=1.2, e0_min=17.0, alpha=0.88, uncertainty=unc),
                         replace=True)
    try:
        _whatif_band(page, live_server, rock_id)
    finally:  # the other pages' tests share the server's database
        with MaterialDatabase.open(db_url) as db:
            db.delete(rock_id)


def _whatif_band(page: Any, live_server: dict[str, Any], rock_id: int) -> None:
    import httpx

    page.goto(live_server["url"] + "/whatif")
    page.wait_for_function("document.getElementById('p80').textContent !== '–'")
    assert page.inner_text("#p80-band") == ""  # the published default rock: no band
    assert "no prediction band" in page.inner_text("#band-note")
    page.select_option("#rock", str(rock_id))
    page.wait_for_function("document.getElementById('p80-band').textContent !== ''")
    with httpx.Client(base_url=live_server["url"]) as c:
        ref = c.post("/api/vsi/predict", json={
            "feed": page.input_value("#feed"), "rotor_radius_m": 0.255, "tip_speed_m_s": 70,
            "material": str(rock_id), "feed_rate_tph": 150}).json()
    lo, hi = (float(v) for v in page.inner_text("#p80-band").strip(" ()").split(" – "))
    assert lo == pytest.approx(ref["P80_band_mm"][0], abs=6e-4)
    assert hi == pytest.approx(ref["P80_band_mm"][1], abs=6e-4)
    assert page.get_attribute("#psd-plot", "data-band") == "yes"
    assert page.inner_text("#band-note").startswith("90 % band")


def test_upload_site_and_calibrate(page: Any, live_server: dict[str, Any],
                                   screenshot: Any) -> None:
    site = REPO / "examples/sites/porphyry_unique_feeds"
    page.goto(live_server["url"] + "/calibrate")
    page.set_input_files("#files", [str(p) for p in sorted(site.iterdir())])
    page.click("#upload-btn")
    page.wait_for_selector("input.train")
    assert page.is_checked('input.train[value="60"]') and page.is_checked(
        'input.train[value="74"]') and not page.is_checked('input.train[value="67"]')
    page.click("#fit-btn")
    page.wait_for_selector("#validation-table", timeout=90_000)
    rows = page.inner_text("#validation-table")
    assert "held-out" in rows and "train" in rows
    assert "fines err %-pt" in rows  # the fines error beside P20/P50/P80
    job = live_server["app"].state.ctx.jobs.list("calibrate")[0]
    for k in job.result["determination"]:  # the fitted models' parameters, as the job's
        assert float(page.inner_text(f'td.param[data-param="{k}"]')) == pytest.approx(
            job.result["params"][k], rel=1e-3), k
    held = [r for r in job.result["validation"] if r["role"] == "held-out"]
    assert held and all(abs(r["P50_error_pct"]) < 15 for r in held)
    page.click("#save-btn")
    page.wait_for_selector("#saved p")
    assert "Porphyry" in page.inner_text("#saved")
    screenshot(page, "calibrate")


def test_materials_filter_and_compare(page: Any, live_server: dict[str, Any],
                                      screenshot: Any) -> None:
    page.goto(live_server["url"] + "/materials")
    page.wait_for_selector("#rock-table")
    page.select_option("#type-filter", "Granite")
    page.wait_for_function("[...document.querySelectorAll('#rock-table tr td:nth-child(3)')]"
                           ".every(td => td.textContent === 'Granite')")
    boxes = page.locator("input.pick")
    boxes.nth(0).check()
    boxes.nth(1).check()
    ids = [int(boxes.nth(k).get_attribute("value")) for k in (0, 1)]
    page.fill("#cmp-speed", "35")
    page.click("#compare-btn")
    page.wait_for_selector("#cmp")
    assert page.locator("#cmp tr").count() == 3
    p50 = [float(page.inner_text(f"#cmp tr:nth-child({i}) td:nth-child(3)")) for i in (2, 3)]
    feed = live_server["workspace"] / page.input_value("#cmp-feed")
    res = CliRunner().invoke(cli, ["materials", "compare", *map(str, ids), "--feed", str(feed),
                                   "--tip-speed-m-s", "35", "--db",
                                   str(live_server["app"].state.ctx.db_url), "--json"])
    rocks = json.loads(res.stdout)["rocks"]  # what `vsikit materials compare` gives
    assert p50 == [pytest.approx(r["P50_mm"], abs=0.0006) for r in rocks]
    assert p50[0] != p50[1]  # two rocks, two products
    screenshot(page, "materials")


def test_optimise_and_apply(page: Any, live_server: dict[str, Any], screenshot: Any) -> None:
    page.goto(live_server["url"] + "/optimize")
    page.wait_for_selector("#opt-case option", state="attached")
    page.click("#opt-run")
    page.wait_for_selector("#opt-answer .setting", timeout=90_000)
    page.wait_for_selector("#pareto-plot .scatterlayer")
    job = live_server["app"].state.ctx.jobs.list("optimize")[0]
    best = job.result["optimization"]["best"]["settings"]["vsi.tip_speed_m_s"]
    assert float(page.inner_text("#opt-answer .setting")) == pytest.approx(best, abs=0.006)
    page.reload()  # the finished job is found again
    page.wait_for_selector("#opt-answer .setting")
    page.click("#opt-apply")
    page.wait_for_selector("#opt-open")
    screenshot(page, "optimize")
    page.click("#opt-open")
    page.wait_for_selector('#diagram g.unit[data-unit="vsi"]')
    assert f"tip_speed_m_s = {best}" in page.input_value("#toml")


@pytest.mark.slow
@pytest.mark.skipif(not Path("/usr/bin/liggghts").exists(), reason="LIGGGHTS not installed")
def test_dem_run_survives_reload(page: Any, live_server: dict[str, Any],
                                 screenshot: Any) -> None:
    page.goto(live_server["url"] + "/dem")
    page.wait_for_selector("#dem-case option", state="attached")
    page.fill("#dem-wall", "4")
    page.click("#dem-run")
    page.wait_for_selector('#runs-table tr[data-run="tiny_ci"]')
    page.reload()
    row = '#runs-table tr[data-run="tiny_ci"] td.run-state'
    page.wait_for_function(f"document.querySelector('{row}') !== null && "
                           f"document.querySelector('{row}').textContent.includes('interrupted')",
                           timeout=60_000)
    steps = page.inner_text('#runs-table tr[data-run="tiny_ci"]')
    assert "/ 30159 steps" in steps
    # the step of the last checkpoint (0 when the limit came before the first restart step)
    last = int(steps.split(" / 30159 steps")[0].split()[-1])
    assert 0 <= last < 30159
    page.fill("#dem-wall", "")
    page.click("#dem-run")  # resumes from that checkpoint
    page.wait_for_function(f"document.querySelector('{row}') !== null && "
                           f"document.querySelector('{row}').textContent.includes('complete')",
                           timeout=180_000)
    job = live_server["app"].state.ctx.jobs.list("dem")[0]
    assert job.result["status"] == "complete"
    assert job.result["resumed_from_step"] == (last or None)
    page.click('button.analyze[data-run="tiny_ci"]')
    page.wait_for_selector("#analysis-table")
    page.wait_for_function("[...document.querySelectorAll('#dem-analysis img')]"
                           ".every(i => i.complete && i.naturalWidth > 0)")
    assert page.locator("#dem-analysis img").count() >= 3
    screenshot(page, "dem")


def test_api_docs_render_without_internet(page: Any, live_server: dict[str, Any]) -> None:
    page.goto(live_server["url"] + "/docs")
    page.wait_for_selector(".opblock-summary-path")
    paths = page.eval_on_selector_all(".opblock-summary-path",
                                      "els => els.map(e => e.textContent.trim())")
    assert "/api/plant/solve" in paths and "/api/vsi/predict" in paths
