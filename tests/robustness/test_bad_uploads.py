"""A live server answers fuzzed uploads with 201 or a 4xx naming the problem, and stays up."""

from __future__ import annotations

from collections import Counter

import httpx
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.deploy.live_server import LiveServer, checkout_command, server_env
from tests.robustness.fuzz_inputs import (
    FUZZ,
    mat_with_data_type,
    spectrum_inputs,
    time_history_inputs,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad-uploads")
    env = server_env(root / "data", checkout=True, load_demo="false")
    with LiveServer(checkout_command(), env, root) as live:
        yield live


def _upload(server: LiveServer, content: bytes, filename: str, **fields) -> httpx.Response:
    return httpx.post(
        f"{server.url}/api/datasets",
        files={"file": (filename, content, "application/octet-stream")},
        data={"quantity": "apparent_mass", **fields},
        timeout=60,
    )


def test_fuzzed_uploads_get_201_or_a_4xx_never_a_5xx(server):
    statuses = Counter()

    @FUZZ
    @given(
        upload=st.one_of(
            spectrum_inputs().map(lambda b: (b, "fuzz.csv", {})),
            time_history_inputs().map(
                lambda b: (
                    b,
                    "rec.csv",
                    {"kind": "time_history", "input": "force_n", "output": "accel_ms2"},
                )  # fmt: skip
            ),
        )
    )
    def fuzz(upload):
        content, filename, fields = upload
        response = _upload(server, content, filename, **fields)
        statuses[response.status_code] += 1
        assert response.status_code < 500, response.text
        assert response.status_code == 201 or response.json()["detail"], response.text

    fuzz()
    assert httpx.get(f"{server.url}/api/health").json()["status"] == "ok"
    assert "Traceback" not in server.log.read_text(errors="replace"), server.log_tail()
    print(
        f"\nfuzzed uploads: requests={sum(statuses.values())} by status {dict(statuses)} "
        f"failures(5xx)=0 server up"
    )


@pytest.mark.xfail(
    strict=True,
    reason="scipy.io.loadmat segfaults on a MAT element with a reserved data type code, "
    "which kills the server process: app.io must refuse such files before scipy reads them",
)
def test_a_crafted_mat_upload_is_refused_and_the_server_stays_up(tmp_path):
    env = server_env(tmp_path / "data", checkout=True, load_demo="false")
    with LiveServer(checkout_command(), env, tmp_path) as live:
        try:
            response = _upload(live, mat_with_data_type(8), "crafted.mat")
        except httpx.TransportError as exc:
            pytest.fail(f"the server died on the upload ({exc}):\n{live.log_tail(5)}")
        assert response.status_code == 422 and "crafted.mat" in response.json()["detail"]
        assert httpx.get(f"{live.url}/api/health").status_code == 200
