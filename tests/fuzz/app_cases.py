"""The app's fuzz corpus: hostile requests to every endpoint, each of which must be refused.

Every state-changing endpoint gets the door attacks (a cross-site page, another port of
127.0.0.1, an ``Origin`` of another site, ``Origin: null``, a foreign ``Host``) and the
body attacks (``text/plain``, a form and a multipart body where JSON is wanted; bytes that
are not JSON, JSON of the wrong shape, 10 000 nested ``[``, an empty body, a body over the
limit); every field of a good body gets values no field takes (a 400-digit integer,
``1e400``, ``NaN``, 10 000 nested ``[``, an object, a NUL in text); every field naming a
workspace file gets names that leave the workspace (``..``, an absolute path, a symbolic
link to a folder outside, a control character); the read endpoints get the same names in
their path and query. :func:`app_verdict` says what one answer was: ``named`` (the
expected 4xx with an ``error``), ``500``, ``traceback``, ``accepted`` (a 2xx: a hole),
``unnamed`` (another 4xx, or no ``error``), ``wrote`` (the workspace changed) or ``hang``.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
PLANT_PATH = "examples/plants/vsi_sand_plant.toml"
PLANT = (REPO / PLANT_PATH).read_text()
FEED = "examples/feeds/feed_0_16.csv"
DIABASE = REPO / "examples" / "sites" / "diabase_one_feed"
#: A symbolic link in the workspace to a folder outside it (made by the corpus fixture).
OUTSIDE_LINK = "outside_link"
APP_KINDS = ("named", "500", "traceback", "accepted", "unnamed", "wrote", "hang")
OWN = "http://127.0.0.1:8765"

#: A good JSON body for every JSON endpoint (each answers 200 to it).
GOOD: Mapping[str, dict[str, Any]] = {
    "/api/plant/model": {"toml": PLANT, "path": PLANT_PATH},
    "/api/plant/view": {"toml": PLANT, "path": PLANT_PATH},
    "/api/plant/edit": {"toml": PLANT, "path": PLANT_PATH, "ops": [
        {"op": "set", "unit": "feed", "param": "rate_tph", "value": "200"}]},
    "/api/plant/save": {"toml": PLANT, "path": "plants/fuzz.toml"},
    "/api/vsi/predict": {"feed": FEED, "rotor_radius_m": 0.255, "tip_speed_m_s": 62.5,
                         "f_mat": 1.36, "e0_min": 15.45, "alpha": 0.85,
                         "beta": [0, 1.4, -0.8, 0.4], "feed_rate_tph": 150,
                         "progeny": "t10"},
    "/api/calibrate/guess": {"files": ["cut_69.csv", "feed.csv"]},
    "/api/calibrate/run": {"site_file": "examples/sites/diabase_one_feed/site.toml",
                           "selection": "lognormal", "appearance": "vsi"},
    "/api/calibrate/save": {"job_id": "0123456789ab", "name": "x"},
    "/api/materials/compare": {"ids": [6, 13], "feed": FEED, "tip_speed_m_s": 60},
    "/api/optimize/run": {"case": "examples/cases/vsi_sand.toml",
                          "spec": "examples/specs/sand_0_4.toml",
                          "vary": ["vsi.tip_speed_m_s=45:85:3"], "pareto": False},
    "/api/optimize/apply": {"job_id": "0123456789ab", "path": "plants/x.toml"},
    "/api/dem/start": {"case": "examples/dem/tiny_ci.toml", "run": False},
    "/api/dem/analyze": {"run": "tiny_ci"},
    "/api/whatif/figures": {"sieves_mm": [1, 4, 16], "passing_pct": [10, 50, 100],
                            "feed_rate_tph": 100},
    "/api/survey/reconcile": {"survey": "examples/surveys/vsi_sand_survey.toml"},
    "/api/survey/fit": {"survey": "examples/surveys/vsi_sand_survey.toml"},
}
#: Fields that name a workspace file or folder.
PATH_FIELDS = {("/api/plant/model", "path"), ("/api/plant/view", "path"),
               ("/api/plant/edit", "path"), ("/api/plant/save", "path"),
               ("/api/vsi/predict", "feed"), ("/api/calibrate/run", "site_file"),
               ("/api/materials/compare", "feed"), ("/api/optimize/run", "case"),
               ("/api/optimize/run", "spec"), ("/api/optimize/apply", "path"),
               ("/api/dem/start", "case"), ("/api/dem/analyze", "run"),
               ("/api/survey/reconcile", "survey"), ("/api/survey/fit", "survey")}
#: Raw JSON values that no field takes.
BAD_VALUES = {"int-400": "9" * 400, "float-1e400": "1e400", "nan": "NaN",
              "deep": "[" * 10_000 + "]" * 10_000, "object": '{"a": 1}',
              "nul-text": '"a\\u0000b"'}
BAD_NAMES = {"dotdot": "../../etc/passwd", "absolute": "/etc/passwd",
             "symlink-out": f"{OUTSIDE_LINK}/secret.toml", "control": "plants/a\\u001bb.toml",
             "nul": "plants/a\\u0000.toml"}
CROSS = {"cross-site": {"origin": "http://127.0.0.2:8765", "sec-fetch-site": "cross-site"},
         "other-port": {"origin": "http://127.0.0.1:9999", "sec-fetch-site": "same-site"},
         "origin-only": {"origin": "http://evil.example"},
         "origin-null": {"origin": "null", "sec-fetch-site": "cross-site"}}


@dataclass(frozen=True)
class AppCase:
    """One hostile request and the statuses that refuse it."""

    id: str
    endpoint: str
    method: str
    path: str
    content: bytes | None = None
    headers: Mapping[str, str] = field(default_factory=dict)
    data: Mapping[str, str] | None = None
    files: tuple[tuple[str, tuple[str, bytes]], ...] = ()
    expect: tuple[int, ...] = (400,)

    def send(self, client: Any) -> Any:
        """Send the request with ``client`` (a :class:`fastapi.testclient.TestClient`)."""
        kw: dict[str, Any] = {"headers": dict(self.headers)}
        if self.content is not None:
            kw["content"] = self.content
        if self.data is not None:
            kw["data"] = dict(self.data)
        if self.files:
            kw["files"] = list(self.files)
        return client.request(self.method, self.path, **kw)


def _method(path: str) -> str:
    return "PUT" if path == "/api/plant/save" else "POST"


def _json(body: Mapping[str, Any]) -> bytes:
    return json.dumps(body).encode()


def _upload_files() -> tuple[tuple[str, tuple[str, bytes]], ...]:
    return tuple(("files", (n, (DIABASE / n).read_bytes())) for n in
                 ("product_69.csv", "product_74.csv", "product_79.csv", "feed.csv"))


UPLOAD_FORM = {"site_name": "Fuzz quarry", "rock_type": "diabase", "rotor_radius_m": "0.255",
               "feed": "feed.csv",
               "tip_speeds_m_s": '{"product_69.csv": 69, "product_74.csv": 74, '
                                 '"product_79.csv": 79}'}
JSON_TYPE = {"content-type": "application/json"}


def _door_cases() -> Iterator[AppCase]:
    """Every state-changing endpoint, each door attack, with an otherwise good request."""
    goods: list[tuple[str, str, str, dict[str, Any]]] = [
        (f"{_method(p)} {p}", _method(p), p, {"content": _json(b), "headers": JSON_TYPE})
        for p, b in GOOD.items()]
    goods += [
        ("POST /api/plant/solve", "POST", "/api/plant/solve",
         {"content": PLANT.encode(), "headers": {"content-type": "text/plain"}}),
        ("POST /api/plant/streams.csv", "POST", "/api/plant/streams.csv",
         {"data": {"toml": PLANT, "path": PLANT_PATH}}),
        ("POST /api/plant/streams.xlsx", "POST", "/api/plant/streams.xlsx",
         {"data": {"toml": PLANT, "path": PLANT_PATH}}),
        ("POST /api/calibrate/upload", "POST", "/api/calibrate/upload",
         {"data": UPLOAD_FORM, "files": _upload_files()}),
        ("POST /api/jobs/{id}/cancel", "POST", "/api/jobs/0123456789ab/cancel", {}),
    ]
    for endpoint, method, path, kw in goods:
        base = dict(kw.get("headers", {}))
        rest = {k: v for k, v in kw.items() if k != "headers"}
        for name, extra in CROSS.items():
            yield AppCase(f"{endpoint}:{name}", endpoint, method, path,
                          headers={**base, **extra}, expect=(403,), **rest)
        yield AppCase(f"{endpoint}:foreign-host", endpoint, method, path,
                      headers={**base, "host": "attacker.example"}, **rest)


def _body_cases() -> Iterator[AppCase]:
    for path, body in GOOD.items():
        method = _method(path)
        ep = f"{method} {path}"
        raw = _json(body)
        for name, headers, kw in [
            ("text-plain", {"content-type": "text/plain"}, {"content": raw}),
            ("form", {}, {"data": {"toml": "x"}}),
            ("multipart", {}, {"files": (("f", ("a.json", raw)),)}),
        ]:
            yield AppCase(f"{ep}:{name}", ep, method, path, headers=headers, expect=(415,),
                          **kw)  # type: ignore[arg-type]
        for name, content, expect in [
            ("not-json", b"\xff\xfe{not json", (400,)), ("empty", b"", (400, 422)),
            ("list", b"[1, 2]", (400, 422)), ("text", b'"x"', (400, 422)),
            ("deep", b"[" * 10_000 + b"]" * 10_000, (400, 422)),
            ("over-limit", b'{"a": "' + b"x" * (1024 * 1024) + b'"}', (413,)),
        ]:
            yield AppCase(f"{ep}:{name}", ep, method, path, content=content,
                          headers=JSON_TYPE, expect=expect)
        for key in body:
            values = dict(BAD_VALUES)
            if (path, key) in PATH_FIELDS:
                values.update({f"name-{k}": json.dumps(v).replace("\\\\u", "\\u")
                               for k, v in BAD_NAMES.items()})
            for name, value in values.items():
                text = json.dumps({**body, key: "__X__"}).replace('"__X__"', value)
                yield AppCase(f"{ep}:{key}={name}", ep, method, path, content=text.encode(),
                              headers=JSON_TYPE, expect=(400, 404, 413, 422))


def _other_cases() -> Iterator[AppCase]:
    ep = "POST /api/plant/solve"
    for name, text in [("int-400", PLANT.replace("rate_tph = 150.0", "rate_tph = " + "9" * 400)),
                       ("deep", "a = " + "[" * 10_000), ("not-utf8", "\udcff"),
                       ("grid-8000", PLANT + "\n[grid]\nsieves_mm = [" + ", ".join(
                           f"{0.01 * 1.001 ** i:.6g}" for i in range(8000)) + "]\n"),
                       ("iterations-true", PLANT + "\n[solver]\nmax_iterations = true\n"),
                       ("csv-outside", PLANT.replace("../feeds/feed_0_16.csv",
                                                     f"../../{OUTSIDE_LINK}/secret.csv"))]:
        body = text.encode("utf-8", "surrogateescape")
        yield AppCase(f"{ep}:{name}", ep, "POST", "/api/plant/solve", content=body,
                      headers={"content-type": "text/plain"})
    ep = "POST /api/calibrate/upload"
    for name, form, files in [
        ("feed-garbage", UPLOAD_FORM, (*_upload_files()[:3],
                                       ("files", ("feed.csv", bytes(range(256)) * 4)))),
        ("product-decreasing", UPLOAD_FORM, (
            ("files", ("product_69.csv", b"sieve_mm,passing_pct\n1,50\n4,40\n16,100\n")),
            *_upload_files()[1:])),
        ("site-control", {**UPLOAD_FORM, "site_name": "a\x1bb"}, _upload_files()),
        ("file-dotdot", UPLOAD_FORM, (("files", ("../../evil.csv", b"sieve_mm,passing_pct\n")),
                                      *_upload_files())),
        ("file-not-csv", UPLOAD_FORM, (("files", ("evil.exe", b"MZ")), *_upload_files())),
        ("speeds-not-json", {**UPLOAD_FORM, "tip_speeds_m_s": "{nope"}, _upload_files()),
        ("speeds-int-400", {**UPLOAD_FORM, "tip_speeds_m_s": '{"product_69.csv": '
                            + "9" * 400 + "}"}, _upload_files()),
        ("speeds-deep", {**UPLOAD_FORM, "tip_speeds_m_s": "[" * 10_000}, _upload_files()),
        ("radius-1e400", {**UPLOAD_FORM, "rotor_radius_m": "1e400"}, _upload_files()),
        ("radius-255", {**UPLOAD_FORM, "rotor_radius_m": "255"}, _upload_files()),
        ("feed-missing", {**UPLOAD_FORM, "feed": "nope.csv"}, _upload_files()),
        ("rock-long", {**UPLOAD_FORM, "rock_type": "g" * 5000}, _upload_files()),
    ]:
        yield AppCase(f"{ep}:{name}", ep, "POST", "/api/calibrate/upload", data=form,
                      files=files, expect=(400, 413, 422))
    for fmt in ("csv", "xlsx", "exe"):
        ep = f"POST /api/plant/streams.{fmt}"
        for name, form in [("deep", {"toml": "a = " + "[" * 10_000}),
                           ("path-dotdot", {"toml": PLANT, "path": "../../etc/passwd"}),
                           ("no-toml", {"path": PLANT_PATH})]:
            if fmt == "exe" and name != "deep":
                continue
            yield AppCase(f"{ep}:{name}", ep, "POST", f"/api/plant/streams.{fmt}", data=form,
                          expect=(400, 404, 422))
    names = {**BAD_NAMES, "long": "a" * 5000 + ".toml", "folder": "examples"}
    for name, value in names.items():
        q = value.replace("\\u001b", "%1B").replace("\\u0000", "%00")
        for ep, url in [("GET /api/plant/open", f"/api/plant/open?path={q}"),
                        ("GET /api/materials/rock", f"/api/materials/rock?name_or_id={q}"),
                        ("GET /api/spec", f"/api/spec?path={q}"),
                        ("GET /api/workspace/{path}", f"/api/workspace/{q}")]:
            if ep == "GET /api/workspace/{path}" and name == "folder":
                continue  # a folder's listing is served
            yield AppCase(f"{ep}:{name}", ep, "GET", url, expect=(400, 404))
    for name, value in [("unknown", "0123456789ab"), ("long", "a" * 5000), ("dotdot", "..")]:
        yield AppCase(f"GET /api/jobs/{{id}}:{name}", "GET /api/jobs/{id}", "GET",
                      f"/api/jobs/{value}", expect=(400, 404))


def app_cases() -> list[AppCase]:
    """Every case of the app corpus (ids unique)."""
    out = [*_door_cases(), *_body_cases(), *_other_cases()]
    ids = [c.id for c in out]
    assert len(ids) == len(set(ids)), "case ids repeat"
    return out


def app_verdict(case: AppCase, response: Any, *, wrote: bool) -> tuple[str, str]:
    """The kind of one answer (one of :data:`APP_KINDS`) and what shows it."""
    text = response.text[:600]
    if "Traceback" in response.text:
        return "traceback", text
    if response.status_code >= 500:
        return "500", f"{response.status_code}: {text}"
    if response.status_code < 400:
        return "accepted", f"{response.status_code}: {text}"
    if wrote:
        return "wrote", "the workspace changed"
    if response.status_code not in case.expect:
        return "unnamed", f"{response.status_code} not in {case.expect}: {text}"
    if response.headers.get("content-type", "").startswith("application/json"):
        if not response.json().get("error"):
            return "unnamed", f"no error in {text}"
    elif "refused" not in response.text:
        return "unnamed", f"no refusal in {text}"
    return "named", ""
