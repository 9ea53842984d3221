"""Cascade and anvil through the tools: plant files, predict, calibrate and optimize."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from vsikit.breakage import RockParameters
from vsikit.calibration import BeltCut, Calibrator
from vsikit.cli.main import app
from vsikit.optimize import Optimizer, Variable, load_evaluator
from vsikit.optimize.spec import spec_from_dict
from vsikit.plant import load_flowsheet, solve
from vsikit.psd import PSD, RosinRammler
from vsikit.vsi.crusher import VSICrusher
from vsikit.vsi.modes import ChamberSettings, ChamberVSI

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
runner = CliRunner()


def test_plant_unit_takes_cascade_and_mode() -> None:
    fs = load_flowsheet(EXAMPLES / "plants" / "vsi_sand_plant.toml")
    base = solve(fs)
    same = solve(fs.with_settings({"vsi.cascade_pct": 0.0, "vsi.mode": "rock"}))
    assert same.streams["vsi.product"].stream.class_tph.tolist() == \
        base.streams["vsi.product"].stream.class_tph.tolist()
    cas = solve(fs.with_settings({"vsi.cascade_pct": 20.0}))
    assert cas.converged and cas.mass_balance_error < 1e-9
    assert cas.units["vsi"].power_kw < base.units["vsi"].power_kw
    # a coarser VSI product sends more back round the loop
    assert cas.streams["recycle_split.out2"].tph > base.streams["recycle_split.out2"].tph
    anvil = solve(fs.with_settings({"vsi.mode": "anvil"}))
    assert anvil.converged and anvil.mass_balance_error < 1e-9
    # anvils square to the stream give the particles 0.996 of the bed's energies: with a
    # bed-calibrated rock the plant makes the same sand, never more (docs/vsi_modes.md)
    sand, anvil_sand = base.products["sand_0_4"].tph, anvil.products["sand_0_4"].tph
    assert sand * 0.99 < anvil_sand <= sand * (1 + 1e-9)


def test_plant_file_mode_error_names_the_field(tmp_path: Path) -> None:
    text = (EXAMPLES / "plants" / "vsi_sand_plant.toml").read_text(encoding="utf-8")
    text = text.replace('type = "vsi"\n', 'type = "vsi"\nmode = "shoe"\n').replace(
        "../feeds/", str(EXAMPLES / "feeds") + "/")
    p = tmp_path / "p.toml"
    p.write_text(text, encoding="utf-8")
    from vsikit.errors import InputError

    with pytest.raises(InputError) as info:
        load_flowsheet(p)
    assert info.value.field == "vsi.mode"


def test_predict_cascade_and_mode_options() -> None:
    args = ["predict", "--feed", str(EXAMPLES / "feeds" / "feed_0_16.csv"),
            "--rotor-radius-m", "0.255", "--tip-speed-m-s", "70", "--fmat", "1.36",
            "--e0min", "15.45", "--alpha", "0.85", "--feed-rate-tph", "150", "--json"]
    out = {}
    for extra in ([], ["--cascade-pct", "25"], ["--mode", "anvil"]):
        r = runner.invoke(app, args + extra)
        assert r.exit_code == 0, r.output
        out[" ".join(extra)] = json.loads(r.stdout)
    base, cas, anvil = out[""], out["--cascade-pct 25"], out["--mode anvil"]
    assert cas["cascade_pct"] == 25.0 and cas["P80_mm"] > base["P80_mm"]
    assert cas["kwh_per_t_vsi_feed"] < base["kwh_per_t_vsi_feed"]
    assert anvil["mode"] == "anvil" and 0.99 < anvil["anvil_energy_ratio"] <= 1.0
    assert base["P80_mm"] <= anvil["P80_mm"] < 1.01 * base["P80_mm"]
    bad = runner.invoke(app, [*args, "--mode", "shoe"])
    assert bad.exit_code == 2 and "mode" in bad.output


def _predict(*extra: str) -> dict[str, float]:
    r = runner.invoke(app, ["predict", "--feed", str(EXAMPLES / "feeds" / "feed_0_16.csv"),
                            "--rotor-radius-m", "0.255", "--material",
                            "Granite, Källered (16 mm)", "--feed-rate-tph", "150", "--json",
                            *extra])
    assert r.exit_code == 0, r.output
    assert "warning" not in r.stderr, r.stderr  # the rock's energy source is the crusher's
    out: dict[str, float] = json.loads(r.stdout)
    return out


def test_anvil_product_responds_to_tip_speed_on_the_cli_path() -> None:
    """Table 3's Källered granite on the example 0/16 feed: P80 at 85 m/s at least 3 %
    finer than at 60 m/s on anvils (it was 7.68 mm at every speed with one energy)."""
    p80 = {v: _predict("--tip-speed-m-s", str(v), "--mode", "anvil")["P80_mm"]
           for v in (60, 70, 85)}
    assert p80[85] <= 0.97 * p80[60] and p80[85] < p80[70] < p80[60]
    for v in (60, 85):  # a cascade with a database rock predicts without a warning too
        cas = _predict("--tip-speed-m-s", str(v), "--cascade-pct", "20", "--mode", "anvil")
        assert cas["P80_mm"] > p80[v]


def test_calibrate_on_cuts_at_different_cascade_ratios() -> None:
    true = RockParameters(0.9, 18.0, 0.9)
    feed = RosinRammler(7.0, 1.3).to_psd()
    base = VSICrusher(0.255, 65.0, true)
    cuts = []
    for v, c in ((55.0, 0.0), (65.0, 15.0), (75.0, 30.0)):
        vsi = ChamberVSI(base.with_tip_speed(v), ChamberSettings(cascade_pct=c))
        prod = vsi.product(feed)
        cuts.append(BeltCut(v, 0.255, feed, PSD(feed.grid, prod.fractions), f"{v:g}/{c:g}",
                            cascade_pct=c))
    # noise-free cuts: no prior, so the fit must return the truth itself (with the default
    # prior, f_mat - which these cuts fix only weakly - is drawn towards the prior's centre)
    cal = Calibrator(appearance="cubic", selection="eq1", vary=("f_mat", "e0_min", "alpha"),
                     seed=0, prior=None).fit(cuts)
    got = cal.params_
    assert got.f_mat == pytest.approx(0.9, rel=0.02)
    assert got.e0_min == pytest.approx(18.0, rel=0.02)
    assert got.alpha == pytest.approx(0.9, rel=0.02)
    assert cal.result_.rms_total_pct < 0.05
    # the same cuts read as full-rotor cuts fit worse: the cascade matters to the model
    plain = [BeltCut(c.tip_speed_m_s, 0.255, c.feed, c.product, c.label) for c in cuts]
    wrong = Calibrator(appearance="cubic", selection="eq1", vary=("f_mat", "e0_min", "alpha"),
                       seed=0, prior=None).fit(plain)
    assert wrong.result_.rms_total_pct > 10 * cal.result_.rms_total_pct


def test_optimizer_trades_cascade_against_tip_speed() -> None:
    ev = load_evaluator(EXAMPLES / "cases" / "vsi_sand.toml")
    spec = spec_from_dict({"spec": {"name": "sand", "min_rate_tph": 50.0,
                                    "max_filler_pct": 10.0},
                           "envelope": [{"sieve_mm": 2.0, "min_pct": 50.0, "max_pct": 90.0}]})
    speed_only = Optimizer("energy").run(ev, spec, [Variable.parse("vsi.tip_speed_m_s=45:85")])
    both = Optimizer("energy").run(ev, spec, [Variable.parse("vsi.tip_speed_m_s=45:85"),
                                              Variable.parse("vsi.cascade_pct=0:30")])
    assert speed_only.feasible and both.feasible
    a, b = speed_only.to_dict()["best"], both.to_dict()["best"]
    assert b["settings"]["vsi.cascade_pct"] > 5.0
    # a cascade needs a faster rotor for the same product, and costs less per tonne
    assert b["settings"]["vsi.tip_speed_m_s"] > a["settings"]["vsi.tip_speed_m_s"] + 1.0
    assert b["metrics"]["kwh_per_t_product"] < a["metrics"]["kwh_per_t_product"]
    assert np.isfinite(b["metrics"]["yield_tph"])


def test_site_file_cuts_carry_cascade_and_mode(tmp_path: Path) -> None:
    from vsikit.calibration import load_site
    from vsikit.errors import InputError

    (tmp_path / "feed.csv").write_text("sieve_mm,passing_pct\n1,10\n4,40\n16,100\n",
                                       encoding="utf-8")
    (tmp_path / "p.csv").write_text("sieve_mm,passing_pct\n1,20\n4,60\n16,100\n",
                                    encoding="utf-8")
    body = ('[site]\nname = "q"\nrock_type = "granite"\nrotor_radius_m = 0.255\n'
            'feed = "feed.csv"\n[[cut]]\ntip_speed_m_s = 69.0\nproduct = "p.csv"\n'
            'cascade_pct = 20\nmode = "anvil"\n')
    (tmp_path / "site.toml").write_text(body, encoding="utf-8")
    cut = load_site(tmp_path / "site.toml").cuts[0]
    assert (cut.cascade_pct, cut.mode) == (20.0, "anvil")
    (tmp_path / "site.toml").write_text(body.replace("cascade_pct = 20", "cascade_pct = 99"),
                                        encoding="utf-8")
    with pytest.raises(InputError) as info:
        load_site(tmp_path / "site.toml")
    assert info.value.field is not None and "cascade_pct" in info.value.field
