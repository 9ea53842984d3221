"""The database stores the breakage model a calibration fitted (schema 5): the progeny model
and its parameters, surface breakage and every parameter's source; a saved rock predicts
exactly as its fit did, by name, on the path a user takes (``predict --material``); on
SQLite and PostgreSQL (``db_url``)."""

import json
from pathlib import Path

import numpy as np
import pytest
from sqlalchemy import create_engine, inspect
from typer.testing import CliRunner

from vsikit.breakage import EnergyT10Appearance, RockParameters
from vsikit.breakage.params import thesis_table3
from vsikit.calibration import Calibrator
from vsikit.calibration.synthetic import synthetic_cuts
from vsikit.cli.main import app
from vsikit.errors import InputError
from vsikit.materials import MaterialDatabase, RockRecord
from vsikit.materials.models import ModelledRock, model_fields
from vsikit.materials.use import stored_rock
from vsikit.psd.io import read_psd_csv
from vsikit.vsi import VSICrusher

REPO = Path(__file__).resolve().parents[2]
FEED = REPO / "examples" / "feeds" / "feed_0_16.csv"
TRUE = RockParameters(0.4, 17.0, 0.88)
T10E = EnergyT10Appearance(0.5, 1.5, 0.9)


def _record(cal: Calibrator, name: str) -> RockRecord:
    p = cal.params_
    return RockRecord(name=name, rock_type="granite", f_mat=p.f_mat, e0_min=p.e0_min,
                      alpha=p.alpha, beta=p.beta, uncertainty=p.uncertainty,
                      **model_fields(p))


@pytest.fixture(scope="module")
def fitted() -> tuple[Calibrator, object]:
    feed = read_psd_csv(FEED)
    cuts = synthetic_cuts(TRUE, feed, [69.0, 79.0], noise_pct=0.5, seed=3, appearance=T10E)
    cal = Calibrator(selection="eq1", seed=0, appearance="t10e", n_candidates=32,
                     n_starts=3).fit(cuts)
    return cal, feed


def test_fit_saved_and_predicted_by_name_is_exactly_the_fit(fitted, db_url):
    cal, feed = fitted
    assert model_fields(cal.params_)["progeny_model"] == "t10e"
    with MaterialDatabase.open(db_url) as db:
        db.add(_record(cal, "Granite, t10e fit"))
        back = db.get("Granite, t10e fit")
    assert back.progeny_model == "t10e"
    assert dict(back.progeny_params) == {k: cal.result_.values[k]
                                         for k in ("t10_max", "t10_rate", "t10_shape")}
    assert dict(back.param_sources) == cal.result_.sources
    rock = stored_rock("Granite, t10e fit", db=db_url)
    assert isinstance(rock, ModelledRock) and isinstance(rock.appearance, EnergyT10Appearance)
    assert rock.progeny == "cubic" and not rock.surface_model.active
    for v in (65.0, 74.0, 85.0):
        fit = cal.predict(feed, v, 0.255).fractions
        by_name = VSICrusher(0.255, v, rock).product(feed).fractions
        assert np.max(np.abs(by_name - fit)) < 1e-12
    # the user's path: predict --material prints the same passing curve
    res = CliRunner().invoke(app, ["predict", "--feed", str(FEED), "--rotor-radius-m", "0.255",
                                   "--tip-speed-m-s", "74", "--material", "Granite, t10e fit",
                                   "--db", db_url, "--json"])
    assert res.exit_code == 0, res.output
    cli = np.array(json.loads(res.output)["passing_pct"])
    assert np.max(np.abs(cli - cal.predict(feed, 74.0, 0.255).passing_pct)) < 1e-12
    # and the stored model matters: the cubic of the same beta gives another product
    cubic = VSICrusher(0.255, 74.0, RockParameters(rock.f_mat, rock.e0_min, rock.alpha))
    assert np.max(np.abs(cubic.product(feed).passing_pct - cli)) > 0.5


def test_every_parameter_is_labelled_and_sources_round_trip(fitted, db_path):
    cal, _ = fitted
    src = cal.result_.sources
    assert set(src) >= {"f_mat", "e0_min", "alpha", "t10_max", "t10_rate", "t10_shape"}
    assert set(src.values()) <= {"cuts", "prior", "held"}
    for k, d in cal.result_.determination.items():
        if d.shrinkage > 0.8:
            assert src[k] == "prior", k
        elif src[k] == "prior":  # the doubling check found the cuts do not fix it
            assert any(m.startswith(f"{k}: set to ") and "stored as prior" in m
                       for m in cal.result_.messages), k
    assert src["t10_shape"] == "held" and src["beta1"] == "held"


def test_fresh_and_migrated_rows_get_their_model_and_labels(v1_db, new_db):
    with MaterialDatabase.open(new_db()) as db:
        seeded = db.list()[0]
    table3 = next(r for r in thesis_table3() if r.label == "Diabase, Ubbarp (19 mm)").params
    assert seeded.progeny_model == table3.progeny
    assert seeded.params.as_dict() == {**table3.as_dict(), **{
        k: v for k, v in seeded.params.as_dict().items() if k not in table3.as_dict()},
        "name": seeded.name}
    labels = dict(seeded.param_sources)  # Eq. 1 is Table 3's; the rest vsikit's defaults
    assert {k for k, v in labels.items() if v == "published"} == {"f_mat", "e0_min", "alpha"}
    assert {labels[k] for k in ("beta2", "t10_max", "surface_rate_kg_kj")} == {"held"}
    with MaterialDatabase.open(v1_db) as db:
        old = db.list()
    assert all(r.progeny_model == "cubic" and r.progeny_params == () and r.surface == ()
               for r in old)
    assert all(r.params.progeny == "cubic" and not r.params.surface_model.active for r in old)
    assert all(set(dict(r.param_sources).values()) == {"unknown"} for r in old)
    engine = create_engine(v1_db)
    cols = {c["name"] for c in inspect(engine).get_columns("rocks")}
    engine.dispose()
    assert {"progeny_model", "progeny_params", "surface", "param_sources"} <= cols


def test_surface_model_is_stored_and_bad_models_are_refused(db_url):
    surface = {"surface_rate_kg_kj": 0.02, "surface_size_ratio": 0.1, "surface_slope": 0.6}
    rec = RockRecord(name="abrading", rock_type="granite", f_mat=1.0, e0_min=20.0, alpha=0.9,
                     progeny_model="t10",
                     progeny_params={"t10_max": 0.3, "t10_rate_t_kwh": 1.2, "fine_slope": 0.5},
                     surface=surface)
    with MaterialDatabase.open(db_url) as db:
        db.add(rec)
        back = db.get("abrading")
    assert dict(back.surface) == surface
    rock = back.params
    assert rock.progeny == "t10" and rock.t10_rate_t_kwh == 1.2 and rock.surface_model.active
    feed = read_psd_csv(FEED)
    direct = RockParameters(1.0, 20.0, 0.9, progeny="t10", t10_max=0.3, t10_rate_t_kwh=1.2,
                            fine_slope=0.5, surface_rate_kg_kj=0.02, surface_size_ratio=0.1,
                            surface_slope=0.6)
    assert np.array_equal(VSICrusher(0.255, 74.0, rock).product(feed).fractions,
                          VSICrusher(0.255, 74.0, direct).product(feed).fractions)
    base = {"name": "x", "rock_type": "granite", "f_mat": 1.0, "e0_min": 20.0, "alpha": 0.9}
    bad = [({"progeny_model": "weibull"}, "progeny_model"),
           ({"progeny_model": "t10e", "progeny_params": {"t10_max": 0.2}}, "progeny_params"),
           ({"progeny_model": "t10-fixed", "progeny_params": {"t10": 2.0, "t10_shape": 0.8}},
            "progeny_params"),
           ({"param_sources": {"f_mat": "guess"}}, "param_sources"),
           ({"surface": {"surface_rate_kg_kj": 1.0}}, "surface"),
           ({"surface": {**surface, "surface_slope": float("nan")}}, "surface"),
           ({"surface": {**surface, "surface_rate_kg_kj": -1.0}}, "surface")]
    for change, field in bad:
        with pytest.raises(InputError) as exc:
            RockRecord(**base, **change)
        assert exc.value.field == field, change
