"""The calibration prior never contains the site's own earlier fit or its source row."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from vsikit.calibration import load_site
from vsikit.calibration.prior import site_prior
from vsikit.cli.main import app

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "examples" / "sites" / "porphyry_unique_feeds" / "site.toml"
runner = CliRunner()


def _fit(db: Path, *extra: str) -> dict:
    res = runner.invoke(app, ["calibrate", str(SITE), "--json", "--db", str(db), *extra])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_saving_a_fit_and_calibrating_again_does_not_shrink_the_uncertainty(tmp_path):
    db = tmp_path / "rocks.sqlite"
    first = _fit(db, "--save", "--force")
    again = _fit(db, "--save", "--force", "--replace")
    renamed = _fit(db, "--save", "--force", "--name", "my porphyry")
    assert {"e50_kj_kg", "strength_size_exp"} <= set(first["stderr"])  # the default model
    for k in (n for n, v in first["stderr"].items() if v is not None):
        assert again["stderr"][k] == pytest.approx(first["stderr"][k], rel=1e-9), k
        assert again["params"][k] == pytest.approx(first["params"][k], rel=1e-9), k
        assert renamed["stderr"][k] == pytest.approx(first["stderr"][k], rel=1e-9), k
    assert "leaving out this site's own records" in first["prior"]


def test_synthetic_site_prior_leaves_out_its_table3_source_row(tmp_path):
    site = load_site(SITE)
    prior = site_prior(site, str(tmp_path / "rocks.sqlite"))
    # Kiruna (f_mat 0.39) is Table 3's only porphyry: without it the centre is every rock's
    assert "porphyry rocks" not in prior.label and "Table 3 source row" in prior.label
    assert float(np.exp(prior.mean["f_mat"])) != pytest.approx(0.39, rel=0.02)


def test_demo_and_cli_give_the_same_fit(tmp_path, monkeypatch):
    from vsikit.report.demo_calibration import calibrate_site

    db = tmp_path / "rocks.sqlite"
    cli = _fit(db)
    cal = calibrate_site(load_site(SITE), str(db)).calibrator
    assert cli["stderr"]
    for k in (n for n, v in cli["stderr"].items() if v is not None):
        assert getattr(cal.params_, k) == pytest.approx(cli["params"][k], rel=1e-9), k
        assert cal.stderr_[k] == pytest.approx(cli["stderr"][k], rel=1e-9), k


def test_values_from_a_prior_never_enter_a_later_prior():
    """A saved rock's f_mat labelled 'prior' (the cuts did not fix it) is left out of the
    next prior's f_mat; its cuts-fixed E0_min and alpha count."""
    from vsikit.breakage.params import thesis_table3
    from vsikit.calibration.prior import Prior
    from vsikit.materials.models import ModelledRock

    granite = [r.params for r in thesis_table3() if r.rock_type == "Granite"]
    every = [r.params for r in thesis_table3()]
    odd = ModelledRock(20.0, 5.0, 1.4, param_sources=(("alpha", "cuts"), ("e0_min", "cuts"),
                                                      ("f_mat", "prior")))
    held = ModelledRock(20.0, 5.0, 1.4, param_sources=(("alpha", "held"), ("e0_min", "prior"),
                                                       ("f_mat", "held")))
    base = Prior.from_rocks(granite, every)
    with_odd = Prior.from_rocks([*granite, odd] * 1, [*every, odd])
    with_held = Prior.from_rocks([*granite, held], [*every, held])
    assert with_odd.mean["f_mat"] == base.mean["f_mat"]          # left out
    assert with_odd.mean["alpha"] != base.mean["alpha"]          # counted
    assert with_held.mean == base.mean and with_held.sd == base.sd
