"""The rock-model controls in headless Chromium: the Calibrate page's selection and
appearance choices (a log-normal fit shows E50 with its unit, not Eq. 1's placeholders),
and the What-if page's explicit log-normal rock with the t10 progeny."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest

pytestmark = [pytest.mark.browser, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[2]
DIABASE = REPO / "examples/sites/diabase_one_feed"


def test_lognormal_fit_shows_e50_and_the_whatif_predicts_a_lognormal_rock(
        page: Any, live_server: dict[str, Any], tmp_path: Path) -> None:
    import httpx

    url = live_server["url"]
    models = httpx.get(url + "/api/calibrate/models").json()
    page.goto(url + "/calibrate")
    page.wait_for_selector("#selection option", state="attached")
    for key, plural in (("selection", "selections"), ("appearance", "appearances")):
        shown = page.eval_on_selector_all(f"#{key} option", "os => os.map(o => o.value)")
        assert shown == list(models[plural])
        assert page.input_value(f"#{key}") == models[f"default_{key}"]  # the command's
    names = []
    for src, name in (("product_69.csv", "cut_69.csv"), ("product_74.csv", "cut_74.csv"),
                      ("product_79.csv", "cut_79.csv"), ("feed.csv", "feed.csv")):
        shutil.copy(DIABASE / src, tmp_path / name)
        names.append(str(tmp_path / name))
    page.set_input_files("#files", names)
    page.wait_for_selector("#roles-table")
    page.fill("#site-name", "Lognormal quarry")
    page.fill("#rock-type", "diabase")
    page.click("#upload-btn")
    page.wait_for_selector("#site-cuts")
    page.select_option("#selection", "lognormal")
    page.select_option("#appearance", "vsi")
    page.click("#fit-btn")
    page.wait_for_selector("#params-table", timeout=120_000)
    res = live_server["app"].state.ctx.jobs.list("calibrate")[0].result
    assert (res["selection"], res["appearance"]) == ("lognormal", "vsi")
    assert page.inner_text("#fit-models") == "selection lognormal, appearance vsi"
    e50 = res["params"]["strength"]["e50_kj_kg"]
    assert float(page.inner_text('td.param[data-param="e50_kj_kg"]')) == pytest.approx(
        e50, rel=1e-3)
    assert page.inner_text('td.unit[data-param="e50_kj_kg"]') == "kJ/kg"
    assert page.inner_text('td.unit[data-param="t10_rate_t_kwh"]') == "t/kWh"
    assert page.locator('td.param[data-param="f_mat"]').count() == 0  # Eq. 1 is unused

    page.goto(url + "/whatif")
    page.wait_for_function("document.getElementById('p80').textContent !== '–'")
    assert page.is_hidden("#lognormal-values") and page.is_hidden("#progeny-field")
    page.select_option("#rock-source", "lognormal")
    assert page.is_visible("#e50") and page.is_hidden("#rock-field")
    with page.expect_response(lambda r: r.url.endswith("/api/vsi/predict") and
                              '"progeny":"t10"' in (r.request.post_data or "")) as got:
        page.select_option("#progeny", "t10")
    sent = json.loads(got.value.request.post_data)
    assert {k: sent[k] for k in ("e50_kj_kg", "strength_sd", "strength_size_exp")} == {
        "e50_kj_kg": float(page.input_value("#e50")),
        "strength_sd": float(page.input_value("#strength-sd")),
        "strength_size_exp": float(page.input_value("#strength-exp"))}
    assert "material" not in sent
    p80 = got.value.json()["P80_mm"]
    page.wait_for_function(f"document.getElementById('p80').textContent === '{p80:.3f}'")
