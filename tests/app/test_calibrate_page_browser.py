"""The Calibrate page in headless Chromium, as a user labels cut files and saves a fit.

Files picked in a file dialog come in name order (cut_69, cut_74, cut_79, feed): the
page must ask which is the feed (pre-filled from the names, shown), fit with the rock
type's prior and show it with each parameter's label, and refuse a poorly determined save
until the user forces it, as ``vsikit calibrate --save --force`` does.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.browser
REPO = Path(__file__).resolve().parents[2]
DIABASE = REPO / "examples/sites/diabase_one_feed"


def cut_files(tmp_path: Path) -> list[str]:
    """The diabase site's files under the names a site's files often have."""
    out = []
    for src, name in (("product_69.csv", "cut_69.csv"), ("product_74.csv", "cut_74.csv"),
                      ("product_79.csv", "cut_79.csv"), ("feed.csv", "feed.csv")):
        shutil.copy(DIABASE / src, tmp_path / name)
        out.append(str(tmp_path / name))
    return out


def fit(page: Any) -> None:
    page.evaluate("document.getElementById('fit-summary').innerHTML = ''")
    page.click("#fit-btn")
    page.wait_for_selector("#params-table", timeout=120_000)


def test_label_feed_fit_with_prior_save_refused_then_forced(
        page: Any, live_server: dict[str, Any], tmp_path: Path) -> None:
    page.goto(live_server["url"] + "/calibrate")
    page.set_input_files("#files", cut_files(tmp_path))  # the dialog's order
    page.wait_for_selector("#roles-table")
    assert "the feed is feed.csv" in page.inner_text("#roles-note")
    assert page.is_checked('input.feed-choice[value="feed.csv"]')
    assert not page.is_checked('input.feed-choice[value="cut_69.csv"]')
    for v in (69, 74, 79):
        assert page.input_value(f'input.cut-speed[data-file="cut_{v}.csv"]') == str(v)
    page.fill("#site-name", "Dialog order quarry")
    page.fill("#rock-type", "diabase")
    page.click("#upload-btn")
    page.wait_for_selector("#site-cuts")
    cuts = page.inner_text("#site-cuts")
    assert "cut_79.csv" in cuts and cuts.count("feed.csv") == 3
    assert page.locator(".coarser").count() == 0

    fit(page)  # with the rock type's prior
    jobs = live_server["app"].state.ctx.jobs
    res = jobs.list("calibrate")[0].result
    assert page.inner_text("#prior").startswith("prior from 1 diabase rocks of sqlite:")
    assert page.inner_text("#prior") == res["prior"]
    for k, d in res["determination"].items():
        assert page.inner_text(f'td.source[data-param="{k}"]').startswith(d["source"])
    sources = {d["source"] for d in res["determination"].values()}
    assert "cuts" in sources and sources <= {"cuts", "cuts and prior", "prior"}, sources
    for k, d in res["determination"].items():  # the fitted models' values, shown to 4 digits
        assert float(page.inner_text(f'td.param[data-param="{k}"]')) == pytest.approx(
            d["value"], rel=1e-3)

    page.uncheck("#use-prior")  # plain least squares: a parameter at its bound, more undetermined
    page.select_option("#selection", "eq1")  # the thesis models, whichever is the default
    page.select_option("#appearance", "cubic")
    fit(page)
    res = jobs.list("calibrate")[0].result
    assert (res["selection"], res["appearance"]) == ("eq1", "cubic")
    assert res["at_bound"] and page.inner_text("#prior").startswith("no prior")
    page.click("#save-btn")
    page.wait_for_selector("#save-refused:not([hidden])")
    refusal = page.inner_text("#save-refusal")
    assert refusal.startswith(f"not saved: {res['at_bound'][0]} sits at a bound")
    assert page.inner_text("#saved") == ""
    page.click("#force-save-btn")
    page.wait_for_selector("#saved-flags")
    assert page.inner_text("#saved-flags") == ", ".join(res["flags"])
    assert "at-bound" in res["flags"]
    assert page.is_hidden("#save-refused")
    from vsikit.materials import MaterialDatabase

    with MaterialDatabase.open(live_server["app"].state.ctx.db_url) as mdb:
        rec = mdb.get("Diabase, Dialog order quarry (calibrated)")
    assert rec.flags == tuple(res["flags"])
    assert rec.f_mat == pytest.approx(res["params"]["f_mat"], rel=1e-12)


def test_feed_taken_as_labelled_and_a_coarser_product_needs_force(
        page: Any, live_server: dict[str, Any], tmp_path: Path) -> None:
    page.goto(live_server["url"] + "/calibrate")
    page.set_input_files("#files", cut_files(tmp_path))
    page.wait_for_selector("#roles-table")
    page.check('input.feed-choice[value="cut_69.csv"]')  # the wrong feed, as upload order had it
    page.fill('input.cut-speed[data-file="cut_74.csv"]', "69")
    page.fill('input.cut-speed[data-file="cut_79.csv"]', "74")
    page.fill('input.cut-speed[data-file="feed.csv"]', "79")
    page.fill("#site-name", "Wrong feed quarry")
    page.fill("#rock-type", "diabase")
    page.click("#upload-btn")
    page.wait_for_selector(".coarser")
    assert page.inner_text(".coarser").startswith("cut 79 m/s: product coarser than its feed")
    assert page.is_visible("#force-fit-box")
    page.click("#fit-btn")
    page.wait_for_selector("#status.error")
    assert "cut 79 m/s: product coarser than its feed at" in page.inner_text("#status")
    assert page.inner_text("#fit-summary") == ""
