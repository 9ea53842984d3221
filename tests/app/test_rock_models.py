"""The app's choice of rock models: the Calibrate page's selection and appearance (the
command's choices and defaults) and the What-if page's explicit rock, whose refusals name
the request field (the model's own check, as ``vsikit predict --lognormal`` has it)."""

from __future__ import annotations

import inspect
from typing import Any

import pytest
from fastapi.testclient import TestClient
from tests.app.test_contract import FEED, run_cli, upload_diabase, ws


def test_models_are_the_calibrators_with_the_commands_defaults(client: TestClient) -> None:
    from vsikit.calibration.parameters import APPEARANCE_NAMES, SELECTION_MODEL_NAMES
    from vsikit.cli.calibrate import calibrate as cli_calibrate
    from vsikit.jobs.calibrate import calibrate_site

    m = client.get("/api/calibrate/models").json()
    assert m["appearances"] == {k: list(v) for k, v in APPEARANCE_NAMES.items()}
    assert m["selections"] == {k: list(v) for k, v in SELECTION_MODEL_NAMES.items()}
    job, cli = inspect.signature(calibrate_site), inspect.signature(cli_calibrate)
    for key in ("appearance", "selection"):  # whichever default is in force, one default
        assert m[f"default_{key}"] == job.parameters[key].default == cli.parameters[key].default
    assert m["units"]["e50_kj_kg"] == "kJ/kg"
    assert m["units"]["f_mat"] == "kg/(kJ·mm)"
    assert (m["units"]["t10_rate_t_kwh"], m["units"]["surface_rate_kg_kj"]) == ("t/kWh", "kg/kJ")
    assert m["units"]["strength_sd"] == m["units"]["strength_size_exp"] == "-"
    named = {n for names in (*m["appearances"].values(), *m["selections"].values())
             for n in names}
    assert set(m["units"]) == named


@pytest.mark.parametrize("field, value", [("appearance", "jk"), ("selection", "weibull")])
def test_unknown_model_fails_the_request_naming_the_field(client: TestClient, field: str,
                                                          value: str) -> None:
    site = upload_diabase(client, f"Unknown {field}")
    r = client.post("/api/calibrate/run", json={"site_file": site["site_file"], field: value})
    assert r.status_code == 400 and r.json()["field"] == field, r.text
    assert repr(value) in r.json()["message"]
    assert client.app.state.ctx.jobs.list("calibrate") == []  # type: ignore[attr-defined]
    res = run_cli("calibrate", ws(client) / site["site_file"], f"--{field}", value, code=2)
    assert r.json()["message"] in res.stderr  # the calibrator's sentence


LOGNORMAL = {"e50_kj_kg": 3.0, "strength_sd": 0.5, "strength_size_exp": 0.8}


@pytest.mark.parametrize("body, field", [
    ({**LOGNORMAL, "strength_sd": 0.0}, "strength_sd"),
    ({**LOGNORMAL, "strength_size_exp": 7.0}, "strength_size_exp"),
    ({"e50_kj_kg": 3.0, "strength_sd": 0.5}, "strength_size_exp"),
    ({**LOGNORMAL, "f_mat": 1.36}, "e50_kj_kg"),
    ({**LOGNORMAL, "progeny": "jk"}, "progeny"),
    ({"material": "6", "progeny": "t10"}, "progeny"),
], ids=["spread-zero", "exponent-high", "exponent-missing", "two-rocks", "progeny-unknown",
        "progeny-of-a-stored-rock"])
def test_explicit_rock_refusals_name_the_field(client: TestClient, body: dict[str, Any],
                                               field: str) -> None:
    r = client.post("/api/vsi/predict", json={"feed": FEED, "rotor_radius_m": 0.255,
                                              "tip_speed_m_s": 74, **body})
    assert r.status_code == 400 and r.json()["field"] == field, r.text


def test_lognormal_bound_is_the_commands(client: TestClient) -> None:
    """One check: the app's refusal is the sentence ``--lognormal`` prints after its
    value's name."""
    r = client.post("/api/vsi/predict", json={"feed": FEED, "rotor_radius_m": 0.255,
                                              "tip_speed_m_s": 74, **LOGNORMAL,
                                              "strength_sd": 0.0})
    res = run_cli("predict", "--feed", ws(client) / FEED, "--rotor-radius-m", 0.255,
                  "--tip-speed-m-s", 74, "--lognormal", 3.0, 0.0, 0.8, code=2)
    assert f"strength_sd: {r.json()['message']}" in res.stderr
