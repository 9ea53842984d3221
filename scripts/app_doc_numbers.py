"""The numbers docs/app.md quotes, computed through the app as a user gets them.

Each generated passage of docs/app.md sits between ``<!-- numbers:NAME -->`` and
``<!-- /numbers:NAME -->``; this script starts the app on a fresh workspace (the bundled
examples, the bundled rock database), asks its JSON API what the pages ask (the Plants
page's open, edit and solve; the What-if page's predict (a database rock and explicit
log-normal values) and figures; the Survey page's
reconcile) and writes each
passage again. ``tests/test_docs_numbers.py`` fails when docs/app.md differs from what
this gives now, so the docs never quote numbers the app no longer gives.

Run from the repository root:
    PYTHONPATH=src .venv/bin/python scripts/app_doc_numbers.py          # print the passages
    PYTHONPATH=src .venv/bin/python scripts/app_doc_numbers.py --write  # update docs/app.md
    PYTHONPATH=src .venv/bin/python scripts/app_doc_numbers.py --check  # exit 1 if stale
"""

from __future__ import annotations

import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "app.md"
PLANT = "examples/plants/vsi_sand_plant.toml"
FEED = "examples/feeds/feed_0_16.csv"
GROSS_SURVEY = "examples/surveys/vsi_sand_survey_gross_error.toml"
#: The What-if page's defaults: rock, rotor radius (m), feed rate (t/h), screen (mm).
ROCK_PREFIX = "Granite, Källered (16"
RADIUS_M, RATE_TPH, SCREEN_MM = 0.255, 150.0, 4.0
#: The What-if page's pre-filled log-normal strength: E50 of 10 mm (kJ/kg), spread, exponent.
LOGNORMAL = {"e50_kj_kg": 2.5, "strength_sd": 0.6, "strength_size_exp": 0.5}
BLOCK = re.compile(r"<!-- numbers:(?P<name>[a-z0-9_]+) -->(?P<body>.*?)<!-- /numbers:(?P=name) -->",
                   re.DOTALL)


class App:
    """The app on a fresh workspace, called as the pages call it."""

    def __init__(self, tmp: Path) -> None:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the test client's httpx notice
            from fastapi.testclient import TestClient
        from vsikit.app.server import create_app

        self.client = TestClient(create_app(tmp / "ws", str(tmp / "rocks.sqlite")),
                                 base_url="http://127.0.0.1")  # a host the app serves
        rocks = self.get("/api/materials")["rocks"]
        self.rock = next(str(r["id"]) for r in rocks if r["name"].startswith(ROCK_PREFIX))

    def get(self, url: str, **params: Any) -> dict[str, Any]:
        r = self.client.get(url, params=params)
        assert r.status_code == 200, r.text
        return dict(r.json())

    def post(self, url: str, body: dict[str, Any]) -> dict[str, Any]:
        r = self.client.post(url, json=body)
        assert r.status_code == 200, r.text
        return dict(r.json())

    def sand_tph(self, tip_speed_m_s: float | None = None) -> float:
        """The Plants page: open the sand plant, set the VSI's tip speed, solve."""
        text = self.get("/api/plant/open", path=PLANT)["toml"]
        if tip_speed_m_s is not None:
            text = self.post("/api/plant/edit", {"toml": text, "path": PLANT, "ops": [
                {"op": "set", "unit": "vsi", "param": "tip_speed_m_s",
                 "value": tip_speed_m_s}]})["toml"]
        view = self.post("/api/plant/view", {"toml": text, "path": PLANT})
        return float(view["result"]["products"]["sand_0_4"]["tph"])

    def predict(self, tip_speed_m_s: float, rock: dict[str, Any] | None = None
                ) -> dict[str, Any]:
        """The What-if page at its defaults and this tip speed (``rock``: explicit values
        instead of the default database rock)."""
        return self.post("/api/vsi/predict", {
            "feed": FEED, "rotor_radius_m": RADIUS_M, "tip_speed_m_s": tip_speed_m_s,
            **(rock or {"material": self.rock}), "allow_energy_mismatch": False,
            "feed_rate_tph": RATE_TPH})

    def figures(self, s: dict[str, Any]) -> dict[str, Any]:
        return self.post("/api/whatif/figures", {
            "sieves_mm": s["sieves_mm"], "passing_pct": s["passing_pct"],
            "feed_rate_tph": RATE_TPH, "screen_aperture_mm": SCREEN_MM})


def _kwh(s: dict[str, Any]) -> float:
    return float(s.get("kwh_per_t_vsi_feed", s.get("specific_energy_kWh_t")))


def plant_sand(app: App) -> str:
    return f"{app.sand_tph():.2f} to {app.sand_tph(40.0):.2f} t/h"


def whatif_p80(app: App) -> str:
    return f"{app.predict(70.0)['P80_mm']:.3f} to {app.predict(32.0)['P80_mm']:.3f} mm"


def whatif_speeds(app: App) -> str:
    """Where body breakage sets in on the slider's 0.5 m/s steps (P80 1 % below the
    feed's), the fines surface breakage makes below it, then P80 and kWh/t along it."""
    low = app.predict(20.0)
    speed, s = 20.0, low
    while s["P80_mm"] > 0.99 * s["feed_P80_mm"] and speed < 100.0:
        speed += 0.5
        s = app.predict(speed)
    p = {v: app.predict(v) for v in (40.0, 60.0, 90.0)}
    return (f"below {speed:g} m/s P80 stays within 1 % of the feed's "
            f"({low['feed_P80_mm']:.2f} mm): few particles break in body, and surface "
            f"breakage alone adds fines ({low['filler_pct']:.2f} % below 0.063 mm at 20 m/s "
            f"against the feed's {low['feed_filler_pct']:.2f} %); then P80 falls to "
            f"{p[40.0]['P80_mm']:.2f} mm at 40 m/s, "
            f"{p[60.0]['P80_mm']:.2f} mm at 60 m/s and {p[90.0]['P80_mm']:.2f} mm at 90 m/s "
            f"while kWh/t of VSI feed rises from {_kwh(p[40.0]):.2f} to {_kwh(p[90.0]):.2f}")


def whatif_sand(app: App) -> str:
    """Sand and fines at 70 m/s, of the VSI product and of the 4 mm screen's undersize."""
    f = app.figures(app.predict(70.0))
    prod, sc = f["product"], f["screened"]
    return (f"at 70 m/s the VSI product holds {prod['sand_pct']:.1f} % sand (< 4 mm, "
            f"{prod['sand_tph']:.1f} t/h of {RATE_TPH:g}) and {prod['fines_pct']:.2f} % fines "
            f"(< 0.063 mm, {prod['fines_tph']:.2f} t/h); the {SCREEN_MM:g} mm screen passes "
            f"{sc['tph']:.1f} t/h, {sc['sand_pct']:.1f} % of it sand and "
            f"{sc['fines_pct']:.2f} % fines")


def whatif_lognormal(app: App) -> str:
    """The page's pre-filled log-normal strength at 70 m/s with each progeny model."""
    c, t = (app.predict(70.0, {**LOGNORMAL, "progeny": p}) for p in ("cubic", "t10"))
    return (f"P80 {c['P80_mm']:.2f} mm and {c['filler_pct']:.2f} % fines (< 0.063 mm) "
            f"with the cubic progeny, P80 {t['P80_mm']:.2f} mm and {t['filler_pct']:.2f} % "
            f"fines with t10")


def survey_gross(app: App) -> str:
    """The Survey page on the faulty-belt-scale survey: reconcile, then leave the flagged
    sample out and reconcile again."""
    body = {"survey": GROSS_SURVEY}
    r = app.post("/api/survey/reconcile", body)
    d = app.post("/api/survey/reconcile", {**body, "drop_flagged": True})
    flagged = ", ".join(f"'{n}'" for n in r["flagged"])
    t = r["samples"][r["flagged"][0]]["tph"] if r["flagged"] else {}
    belt = (f" (measured {t['measured']:.1f} t/h, reconciled {t['reconciled']:.1f} t/h)"
            if t else "")
    return (f"chi-square {r['chi2']:.1f} on {r['dof']} degrees of freedom (critical "
            f"{r['chi2_critical']:.1f} at {100 * r['alpha']:g} %) and flags {flagged}{belt}; "
            f"with it left out, chi-square {d['chi2']:.1f} on {d['dof']} and a feed of "
            f"{d['feed_tph']:.1f} t/h")


#: Passage name -> what computes it.
PASSAGES: dict[str, Callable[[App], str]] = {
    "plant_sand": plant_sand, "whatif_p80": whatif_p80, "whatif_speeds": whatif_speeds,
    "whatif_sand": whatif_sand, "whatif_lognormal": whatif_lognormal,
    "survey_gross": survey_gross,
}


def compute() -> dict[str, str]:
    """Every passage, computed now through the app."""
    with tempfile.TemporaryDirectory() as tmp:
        app = App(Path(tmp))
        try:
            return {name: make(app) for name, make in PASSAGES.items()}
        finally:
            app.client.app.state.ctx.jobs.shutdown()  # type: ignore[attr-defined]


def quoted(text: str) -> dict[str, str]:
    """The passages a document quotes now."""
    return {m["name"]: m["body"] for m in BLOCK.finditer(text)}


def rewrite(text: str, passages: dict[str, str]) -> str:
    """``text`` with each generated passage replaced (the rest untouched)."""
    def one(m: re.Match[str]) -> str:
        name = m["name"]
        return f"<!-- numbers:{name} -->{passages.get(name, m['body'])}<!-- /numbers:{name} -->"
    return BLOCK.sub(one, text)


def main(argv: list[str]) -> int:
    passages = compute()
    text = DOC.read_text(encoding="utf-8")
    missing = sorted(set(passages) - set(quoted(text)))
    if missing and "--write" not in argv and "--check" not in argv:
        missing = []
    if missing:
        print(f"error: {DOC.name} has no passage {', '.join(missing)}", file=sys.stderr)
        return 2
    if "--write" in argv:
        DOC.write_text(rewrite(text, passages), encoding="utf-8")
    elif "--check" in argv:
        stale = {k: v for k, v in quoted(text).items() if passages.get(k, v) != v}
        for name in stale:
            print(f"stale: {name}: docs say {stale[name]!r}, the app gives "
                  f"{passages[name]!r}", file=sys.stderr)
        return 1 if stale else 0
    else:
        for name, body in passages.items():
            print(f"{name}: {body}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
