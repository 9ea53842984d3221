"""Every hostile request of the app corpus is refused: the right 4xx, an ``error``, no change."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest
from app_cases import OUTSIDE_LINK, OWN, AppCase, app_cases, app_verdict
from fastapi.testclient import TestClient
from verdict import snapshot, time_limit

CASES = app_cases()


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[TestClient, Path]]:
    """One app for the corpus, its workspace holding a link to a folder outside it."""
    from vsikit.app.server import create_app

    root = tmp_path_factory.mktemp("app")
    outside = root / "outside"
    outside.mkdir()
    (outside / "secret.toml").write_text('secret = "do-not-show"\n')
    (outside / "secret.csv").write_text("sieve_mm,passing_pct\n1,5\n16,100\n")
    app = create_app(root / "ws", str(root / "rocks.sqlite"), max_upload_bytes=5 * 1024 * 1024)
    with TestClient(app, base_url=OWN) as client:
        os.symlink(outside, root / "ws" / OUTSIDE_LINK)
        yield client, root / "ws"


def test_corpus_covers_every_endpoint(served: tuple[TestClient, Path]) -> None:
    client, _ = served
    paths = client.app.openapi()["paths"]  # type: ignore[attr-defined]
    wanted = {f"{m.upper()} {p.replace('{fmt}', 'csv').replace('{job_id}', 'id')}"
              for p, ops in paths.items() for m in ops} - {"GET /healthz", "GET /api/plant/list",
                                                           "GET /api/feeds", "GET /api/specs",
                                                           "GET /api/materials",
                                                           "GET /api/dem/cases",
                                                           "GET /api/dem/runs",
                                                           "GET /api/workspace",
                                                           "GET /api/jobs",
                                                           "GET /api/optimize/cases",
                                                           "GET /api/survey/list",
                                                           "GET /api/calibrate/models"}
    have = {c.endpoint.replace("{path}", "path").replace("{id}", "id") for c in CASES}
    wanted = {w.replace("{path}", "path") for w in wanted}
    assert wanted <= have, wanted - have
    assert len(CASES) >= 300


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_request_is_refused(case: AppCase, served: tuple[TestClient, Path]) -> None:
    client, ws = served
    before = snapshot(ws)
    with time_limit(60):
        response = case.send(client)
    kind, detail = app_verdict(case, response, wrote=snapshot(ws) != before)
    assert kind == "named", f"{kind}: {detail}"
    assert "do-not-show" not in response.text
