"""Hardening of the served API: body limits, token first, echoes, methods, browser protections."""

import socket

import pytest
from webtools import make_settings, open_client

TOKEN = "s3cret-token"
LIMIT = 1000  # a non-default GLOVELAB_MAX_UPLOAD_BYTES
TOO_LARGE = f"exceeds the upload limit of {LIMIT} bytes (GLOVELAB_MAX_UPLOAD_BYTES)"
POSTS = ["/api/predict", "/api/projects", "/api/datasets", "/api/calibrate/hand", "/api/diagnose"]


@pytest.fixture
def small(tmp_path):
    with open_client(make_settings(tmp_path, max_upload_bytes=LIMIT)) as client:
        yield client


def _chunks(total: int, size: int = 500):
    for _ in range(total // size):
        yield b" " * size


@pytest.mark.parametrize("path", POSTS)
def test_bodies_over_the_limit_get_a_json_413(small, path):
    json_type = {"content-type": "application/json"}
    told = small.post(path, content=b" " * (LIMIT + 1), headers=json_type)
    assert told.status_code == 413, told.text
    assert told.json()["detail"] == f"request body of {LIMIT + 1} bytes {TOO_LARGE}"
    chunked = small.post(path, content=_chunks(20 * LIMIT), headers=json_type)
    assert chunked.status_code == 413 and TOO_LARGE in chunked.json()["detail"]


def test_multipart_over_the_limit_gets_a_json_413(small):
    form_type = {"content-type": "multipart/form-data; boundary=x"}
    r = small.post("/api/datasets", content=_chunks(200 * LIMIT), headers=form_type)
    assert r.status_code == 413 and TOO_LARGE in r.json()["detail"]
    r = small.post("/api/datasets", files={"file": ("a.csv", b"#" * (2 * LIMIT))},
                   data={"quantity": "apparent_mass"})  # fmt: skip
    assert r.status_code == 413 and "file 'a.csv' exceeds" in r.json()["detail"]


def test_the_token_is_checked_before_the_body_is_read(tmp_path):
    with open_client(make_settings(tmp_path, api_token=TOKEN, max_upload_bytes=LIMIT)) as client:
        json_type = {"content-type": "application/json"}
        r = client.post("/api/predict", content=b"{not json", headers=json_type)
        assert r.status_code == 401
        r = client.post("/api/predict", content=b" " * (10 * LIMIT), headers=json_type)
        assert r.status_code == 401 and "missing API token" in r.json()["detail"]
        auth = {**json_type, "Authorization": f"Bearer {TOKEN}"}
        assert client.post("/api/predict", content=b"{not json", headers=auth).status_code == 422


def test_a_huge_bad_cell_is_not_echoed_whole(client):
    cell = b"x" * 2_000_000
    bad = b"frequency_hz,real,imag\n10,1,0\n20," + cell + b",0\n30,1,0\n40,1,0\n50,1,0\n"
    r = client.post("/api/datasets", files={"file": ("a.csv", bad)},
                    data={"quantity": "apparent_mass"})  # fmt: skip
    assert r.status_code == 422
    assert len(r.content) < 2000, len(r.content)
    detail = r.json()["detail"]
    assert "a.csv, line 3" in detail and "(2000000 characters)" in detail


def test_a_file_past_the_point_limit_is_refused_before_parsing(tmp_path):
    with open_client(make_settings(tmp_path, max_points=50)) as client:
        rows = b"".join(b"%d,1,0\n" % (f + 1) for f in range(2000))
        r = client.post("/api/datasets", files={"file": ("long.csv", b"f,re,im\n" + rows)},
                        data={"quantity": "apparent_mass"})  # fmt: skip
        assert r.status_code == 422
        assert (
            "long.csv: 2001 lines; the limit is 50 data rows (GLOVELAB_MAX_POINTS)"
            in (r.json()["detail"])
        )


def test_a_file_past_the_point_limit_is_not_parsed(monkeypatch, tmp_path):
    import app.web.routes.datasets as routes

    def never(*args, **kwargs):
        raise AssertionError("parsed a file the line count already refuses")

    monkeypatch.setattr(routes, "read_spectrum", never)
    with open_client(make_settings(tmp_path, max_points=10)) as client:
        rows = b"".join(b"%d,1,0\n" % (f + 1) for f in range(5000))
        r = client.post("/api/datasets", files={"file": ("long.csv", rows)},
                        data={"quantity": "apparent_mass"})  # fmt: skip
        assert r.status_code == 422 and "GLOVELAB_MAX_POINTS" in r.json()["detail"]


@pytest.mark.parametrize("value", [True, "12", None, [1.0]])
def test_numbers_are_strict(client, value):
    r = client.post("/api/predict", json={"parameters": {"k1": value}})
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "parameters", "k1"]
    r = client.post("/api/predict", json={"grid": {"n": "150"}})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "grid", "n"]
    r = client.post("/api/predict", json={"frequency_hz": [10, "20"]})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "frequency_hz", 1]
    r = client.post("/api/predict", json={"measured_curves": 0})
    assert r.status_code == 422 and r.json()["detail"][0]["loc"] == ["body", "measured_curves"]
    assert client.post("/api/predict", json={"parameters": {"k1": 2500}}).status_code == 200


@pytest.mark.parametrize(
    ("method", "path", "allow"),
    [
        ("PUT", "/api/models", "GET, HEAD"),
        ("DELETE", "/api/predict", "POST"),
        ("PATCH", "/api/projects/abc", "DELETE, GET, HEAD, PUT"),
        ("POST", "/static/app.js", "GET, HEAD"),
        ("DELETE", "/api/datasets", "GET, HEAD, POST"),
    ],
)
def test_405_names_the_allowed_methods(client, method, path, allow):
    r = client.request(method, path)
    assert r.status_code == 405 and r.headers["allow"] == allow
    assert "detail" in r.json()


@pytest.mark.parametrize("path", ["/", "/api/models", "/api/health", "/api/projects", "/docs"])
def test_head_answers_like_get_without_a_body(client, path):
    got, head = client.get(path), client.head(path)
    assert got.status_code == head.status_code == 200
    assert head.content == b"" and got.content
    assert head.headers["content-type"] == got.headers["content-type"]


def test_browser_protection_headers(client):
    page = client.get("/")
    csp = page.headers["content-security-policy"]
    assert "script-src 'self';" in csp and "frame-ancestors 'none'" in csp
    assert "unsafe-eval" not in csp and "script-src 'self' 'unsafe-inline'" not in csp
    for path in ["/", "/api/models", "/static/js/main.js", "/nowhere"]:
        r = client.get(path)
        assert r.headers["x-content-type-options"] == "nosniff"
        assert r.headers["x-frame-options"] == "DENY"
        assert "content-security-policy" in r.headers


@pytest.mark.parametrize("path", ["/docs", "/redoc", "/docs/oauth2-redirect"])
def test_docs_allow_exactly_their_own_inline_scripts(client, path):
    import base64
    import hashlib
    import re

    r = client.get(path)
    csp = r.headers["content-security-policy"]
    inline = re.findall(r"<script>(.*?)</script>", r.text, re.DOTALL)
    hashes = re.findall(r"'sha256-([^']+)'", csp)
    expected = [base64.b64encode(hashlib.sha256(s.encode()).digest()).decode() for s in inline]
    assert hashes == expected
    assert "'unsafe-inline'" not in csp.split("script-src")[1].split(";")[0]


@pytest.mark.parametrize("host", ["evil.example", "127.0.0.1.evil.example:8000", "localhost.:80"])
def test_unknown_hosts_are_refused(client, host):
    r = client.get("/api/health", headers={"host": host})
    assert r.status_code == 400 and "GLOVELAB_ALLOWED_HOSTS" in r.json()["detail"]


@pytest.mark.parametrize("host", ["localhost:8000", "127.0.0.1", "[::1]:8000", "LOCALHOST"])
def test_local_hosts_are_served(client, host):
    assert client.get("/api/health", headers={"host": host}).status_code == 200


def test_allowed_hosts_setting(tmp_path):
    settings = make_settings(tmp_path, allowed_hosts="localhost, *.lab.example")
    with open_client(settings) as client:
        assert client.get("/api/models", headers={"host": "glove.lab.example"}).status_code == 200
        assert client.get("/api/models", headers={"host": "lab.example.com"}).status_code == 400
        assert client.get("/api/models", headers={"host": "127.0.0.1"}).status_code == 400


def test_cross_site_posts_are_refused(client):
    csv = b"frequency_hz,real,imag\n" + b"".join(b"%d,1,0\n" % f for f in range(10, 60, 10))
    form = {"files": {"file": ("a.csv", csv)}, "data": {"quantity": "apparent_mass"}}
    evil = {"origin": "http://evil.example"}
    r = client.post("/api/datasets", headers=evil, **form)
    assert r.status_code == 403 and "http://evil.example" in r.json()["detail"]
    assert client.post("/api/datasets", headers={"origin": "null"}, **form).status_code == 403
    assert client.delete("/api/projects/x", headers=evil).status_code == 403
    assert client.get("/api/datasets", headers=evil).json()["datasets"] == []
    same = {"origin": "http://localhost"}
    assert client.post("/api/datasets", headers=same, **form).status_code == 201
    assert client.post("/api/datasets", **form).status_code == 201  # a lab script: no Origin


def test_a_token_holder_may_post_from_another_origin(tmp_path):
    with open_client(make_settings(tmp_path, api_token=TOKEN)) as client:
        headers = {"origin": "http://notebook.lab:8888", "Authorization": f"Bearer {TOKEN}"}
        assert client.post("/api/projects", json={"name": "p"}, headers=headers).status_code == 201
        r = client.post("/api/projects", json={"name": "p"}, headers={"origin": "http://x"})
        assert r.status_code == 401


def test_serve_allows_the_address_it_binds():
    from app.commands.serve import _bound_names

    assert _bound_names("10.1.2.3") == ["10.1.2.3"]
    assert _bound_names("::1") == ["[::1]"]
    names = _bound_names("0.0.0.0")
    assert socket.gethostname().lower() in names and all(n == n.lower() for n in names)


FREQ = [10.0, 20.0, 40.0, 80.0, 160.0]
PAIRS = [
    ({"real": [1.0] * 5}, 422),
    ({"magnitude": [1.0] * 5}, 201),  # magnitude-only
    ({"magnitude": [1.0] * 5, "phase_deg": [0.0] * 5, "imag": [0.0] * 5}, 422),
    ({}, 422),
    ({"real": [1.0] * 5, "imag": [0.0] * 5, "magnitude": [1.0] * 5}, 422),
    ({"real": [1.0] * 5, "imag": [0.0] * 5}, 201),
    ({"magnitude": [1.0] * 5, "phase_deg": [0.0] * 5}, 201),
    ({"real": [1.0] * 5, "imag": [0.0] * 5, "magnitude": [1.0] * 5, "phase_deg": [0.0] * 5}, 201),
]


@pytest.mark.parametrize(("arrays", "status"), PAIRS)
def test_the_schema_states_which_arrays_go_together(client, arrays, status):
    from jsonschema import Draft202012Validator

    operation = client.get("/openapi.json").json()["paths"]["/api/datasets"]["post"]
    schema = operation["requestBody"]["content"]["application/json"]["schema"]
    body = {"quantity": "apparent_mass", "frequency_hz": FREQ, **arrays}
    assert Draft202012Validator(schema).is_valid(body) == (status == 201)
    assert client.post("/api/datasets", json=body).status_code == status


@pytest.mark.parametrize(
    ("body", "status"),
    [({"grid": {"n": 10}, "frequency_hz": [10.0]}, 422), ({"grid": {"n": 10}}, 200),
     ({"frequency_hz": [10.0]}, 200), ({}, 200), ({"grid": None, "frequency_hz": None}, 200)],
)  # fmt: skip
def test_the_schema_states_grid_or_frequencies(client, body, status):
    from jsonschema import Draft202012Validator

    document = client.get("/openapi.json").json()
    schema = {"$ref": "#/components/schemas/PredictRequest", "components": document["components"]}
    assert Draft202012Validator(schema).is_valid(body) == (status == 200)
    assert client.post("/api/predict", json=body).status_code == status
