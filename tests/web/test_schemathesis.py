"""Property-based runs against the app's own OpenAPI schema: no 5xx, no schema violations.

Two phases, each on its own server:

* per operation, 30 generated cases; the ids in them are either generated (unknown: 404) or the
  stored demo datasets', project's and job's (seeded by hooks), so that calibrate, diagnose,
  predict, projects and jobs answer 2xx too, and their answers are validated;
* stateful: schemathesis follows the schema's OpenAPI links (an upload's or the demo's dataset ids
  into calibrations, diagnoses, predictions and projects; a job's id into ``GET /api/jobs``).

Each phase prints, per operation, the cases run and how many answered 2xx:
``python3 -m pytest tests/web/test_schemathesis.py -q -s``.
"""

import time
import zlib
from collections import Counter, defaultdict

import pytest
import schemathesis
from hypothesis import HealthCheck, Phase, settings
from hypothesis.errors import FlakyReplay, FlakyStrategyDefinition
from schemathesis.openapi.checks import EnsureResourceAvailability
from webtools import make_settings, open_client

pytestmark = pytest.mark.slow
TOKEN = "schemathesis-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
#: Request timeout [s], for schemathesis' default of 10 s: a synchronous calibration of up to
#: 64 starts with a joint transmissibility can take longer than that on a loaded 2-core machine
#: (a fresh-clone CI run timed out on one). This test checks conformance, not speed.
REQUEST_TIMEOUT_S = 120.0
# Every check but positive_data_acceptance: the schema cannot say that, say, real and imag need as
# many values as frequency_hz; such requests are rightly refused with 422.
EXCLUDED = [schemathesis.checks.positive_data_acceptance]
#: Operations whose 2xx answers the seeded phase must reach (method, path).
MUST_REACH = [
    ("POST", "/api/calibrate/hand"),
    ("POST", "/api/calibrate/glove"),
    ("POST", "/api/calibrate/hand/jobs"),
    ("POST", "/api/calibrate/glove/jobs"),
    ("POST", "/api/diagnose"),
    ("POST", "/api/predict"),
    ("POST", "/api/projects"),
    ("GET", "/api/jobs/{job_id}"),
    ("GET", "/api/datasets/{dataset_id}"),
    ("GET", "/api/projects/{project_id}"),
]
#: The stateful phase: scenarios of up to 10 steps, runs of 25, repeated for STATEFUL_BUDGET_S [s]
STATEFUL_SETTINGS = settings(
    max_examples=25,
    stateful_step_count=10,
    deadline=None,
    phases=[Phase.generate],
    database=None,
    suppress_health_check=list(HealthCheck),
)
STATEFUL_BUDGET_S = 60.0
#: ... or longer, up to this, until each group below answered 2xx at least once (a loaded machine).
STATEFUL_CAP_S = 180.0
#: What the links must lead the stateful run into: groups of operations, each reached when one of
#: them answered 2xx. Each group is a target of several links, so that a run reaches it whatever
#: scenarios it happens to draw. A target of one link only (diagnose and predict: the demo's) is
#: reached or not by chance, and the chance is shared by every run of a session: a fresh-clone CI
#: run followed the demo's Diagnose link in none of 58 runs (723 diagnose requests, all with
#: generated ids), where local runs followed it 5-28 times. That every link leads to a 2xx is
#: asserted without chance by tests/web/test_schemas.py (it follows each one); the seeded phase
#: above validates diagnose's 2xx answers against the schema.
STATEFUL_MUST_REACH = {
    "a calibration": ("POST /api/calibrate/hand", "POST /api/calibrate/glove",
                      "POST /api/calibrate/hand/jobs", "POST /api/calibrate/glove/jobs"),
    "a job's status": ("GET /api/jobs/{job_id}",),
    "a stored dataset": ("GET /api/datasets/{dataset_id}",
                         "GET /api/datasets/{dataset_id}/original"),
}  # fmt: skip


def _served(tmp, token: str | None = TOKEN):
    """Return an entered TestClient on a fresh database with the demo data."""
    config = make_settings(
        tmp,
        load_demo=True,
        max_points=2000,
        api_token=token,
        allowed_hosts="localhost,testserver",  # schemathesis' ASGI Host
        job_workers=1,
        max_pending_jobs=64,  # fewer 429s: the jobs a run starts wait, one at a time
        shutdown_grace_s=0.0,  # running jobs stop at their next progress report
    )
    client = open_client(config)
    client.__enter__()  # runs the lifespan: store, job runner, demo data
    if token:
        client.headers.update(AUTH)
    return client


def _seeds(client) -> dict:
    """Store what the seeded cases refer to: the demo datasets, a project, a finished job."""
    demo = {q: d["id"] for q, d in client.post("/api/datasets/demo").json()["datasets"].items()}
    project = client.post("/api/projects", json={"name": "seed", "datasets": demo}).json()["id"]
    body = {"dataset_id": demo["dynamic_stiffness"], "starts": 1}
    job = client.post("/api/calibrate/glove/jobs", json=body).json()["job_id"]
    deadline = time.monotonic() + 120
    while client.get(f"/api/jobs/{job}").json()["status"] != "done":
        assert time.monotonic() < deadline, "the seed calibration job did not finish"
        time.sleep(0.1)
    return {"demo": demo, "project": project, "job": job}


def _seeded_body(path: str, body, seeds: dict):
    """Return `body` with its dataset and project ids replaced by stored ones of the right kind."""
    if not isinstance(body, dict):
        return body
    demo, body = seeds["demo"], dict(body)
    if path.startswith("/api/calibrate/"):
        part = path.split("/")[3]
        if isinstance(body.get("dataset_id"), str):
            body["dataset_id"] = demo["apparent_mass" if part == "hand" else "dynamic_stiffness"]
        if isinstance(body.get("transmissibility_id"), str):
            body["transmissibility_id"] = demo["transmissibility"]
    if isinstance(body.get("datasets"), dict):  # predict, diagnose, projects: {quantity: id}
        body["datasets"] = {
            q: demo.get(q, v) if isinstance(v, str) else v for q, v in body["datasets"].items()
        }
    for quantity in ("apparent_mass", "dynamic_stiffness"):  # screen, design map: id lists
        if isinstance(body.get(quantity), list):
            body[quantity] = [demo[quantity]] * len(body[quantity])
    if isinstance(body.get("project_id"), str):
        body["project_id"] = seeds["project"]
    return body


def _seeded(case, seeds: dict):
    """Return `case` with stored ids in its body and path parameters."""
    case.body = _seeded_body(case.path, case.body, seeds)
    case.path_parameters = _seeded_path(case.method, case.path_parameters, seeds)
    return case


def _seeded_path(method: str, params, seeds: dict):
    """Return `params` with a stored dataset, project or job id (never for a DELETE)."""
    if not isinstance(params, dict) or method == "DELETE":
        return params
    stored = {
        "dataset_id": seeds["demo"]["apparent_mass"],
        "project_id": seeds["project"],
        "job_id": seeds["job"],
    }
    return {k: stored.get(k, v) if isinstance(v, str) else v for k, v in params.items()}


def _mode(case) -> str:
    return "negative" if case.meta.generation.mode.is_negative else "positive"


def _reached(counts: dict) -> set[str]:
    """Return the operations of `counts` that answered 2xx at least once."""
    return {label for label, got in counts.items() if any(200 <= s < 300 for _, s in got)}


def _groups_missed(counts: dict) -> set[str]:
    """Return the groups of STATEFUL_MUST_REACH none of whose operations answered 2xx."""
    reached = _reached(counts)
    return {group for group, labels in STATEFUL_MUST_REACH.items() if not reached & set(labels)}


def _report(phase: str, counts: dict) -> None:
    """Print, per documented operation, the cases and 2xx answers by generation mode."""
    print(f"\nschemathesis {phase}: per operation, cases (2xx) of positive / negative data")
    for label, statuses in sorted(counts.items()):
        if set(statuses) <= {("negative", 405), ("positive", 405)}:
            continue  # an undocumented method, answered 405
        cells = []
        for mode in ("positive", "negative"):
            mine = {status: n for (m, status), n in statuses.items() if m == mode}
            ok = sum(n for status, n in mine.items() if 200 <= status < 300)
            cells.append(f"{sum(mine.values()):4d} ({ok:3d})")
        positive = {status: n for (m, status), n in sorted(statuses.items()) if m == "positive"}
        print(f"  {label:42s} {' / '.join(cells)}  positive: {positive}")


SEEDED_COUNTS: dict[str, Counter] = defaultdict(Counter)


@pytest.fixture(scope="module")
def api_schema(tmp_path_factory):
    client = _served(tmp_path_factory.mktemp("schemathesis"))
    seeds = _seeds(client)
    loaded = schemathesis.openapi.from_asgi("/openapi.json", client.app)

    @loaded.hook
    def map_case(context, case):
        # Half the positive cases (by a hash of their data, so a case replays the same) keep the
        # generated ids (unknown: 404), half refer to stored data; negative cases stay as
        # generated (seeding would make some of them valid).
        if case.meta is None or case.meta.generation.mode.is_negative:
            return case
        if zlib.crc32(repr((case.body, case.path_parameters)).encode()) % 2:
            return case
        return _seeded(case, seeds)

    yield loaded
    client.__exit__(None, None, None)
    _report("seeded", SEEDED_COUNTS)


schema = schemathesis.pytest.from_fixture("api_schema")


@schema.parametrize()
@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
def test_api_conforms_to_its_schema(case):
    response = case.call_and_validate(
        headers=AUTH, excluded_checks=EXCLUDED, timeout=REQUEST_TIMEOUT_S
    )
    SEEDED_COUNTS[f"{case.method} {case.path}"][_mode(case), response.status_code] += 1


def test_the_seeded_run_reached_calibrate_diagnose_and_jobs():
    if not SEEDED_COUNTS:
        pytest.skip("test_api_conforms_to_its_schema did not run")
    missed = {f"{method} {path}" for method, path in MUST_REACH} - _reached(SEEDED_COUNTS)
    assert not missed, dict(SEEDED_COUNTS)


def test_stateful_links_reach_calibrations_jobs_and_datasets(tmp_path):
    # Without a token: a negative case missing its Authorization header would be made valid by
    # a header added here (the seeded phase and tests/web/test_auth.py cover the token).
    client = _served(tmp_path, token=None)
    # A project the state machine cannot reach (its id is in no answer it sees) holds the demo
    # datasets, so their DELETE answers 409 and the ids of every demo answer stay live. Without
    # it, a scenario that deletes the demo apparent mass turns the links of every earlier demo
    # answer into 404s; a fresh-clone CI run deleted it 350 times and never reached a 2xx of
    # diagnose or the hand calibration in 45 runs. Uploaded datasets stay deletable.
    demo = {q: d["id"] for q, d in client.post("/api/datasets/demo").json()["datasets"].items()}
    keeper = client.post("/api/projects", json={"name": "keeps the demo data", "datasets": demo})
    assert keeper.status_code == 201, keeper.text
    counts: dict[str, Counter] = defaultdict(Counter)
    try:
        loaded = schemathesis.openapi.from_asgi("/openapi.json", client.app)

        @loaded.hook
        def filter_failure(context, failure, case, response):
            # A project updated to name an unknown dataset answers 404 (documented: "No such
            # project or dataset"; the detail names the field), which is not the project gone.
            return not (
                isinstance(failure, EnsureResourceAvailability)
                and str(response.json().get("detail", "")).startswith("datasets.")
            )

        machine = loaded.as_state_machine()

        class Links(machine):
            def get_call_kwargs(self, case):
                return {"timeout": REQUEST_TIMEOUT_S}

            def after_call(self, response, case):
                super().after_call(response, case)
                counts[f"{case.method} {case.path}"][_mode(case), response.status_code] += 1

            def validate_response(self, response, case, additional_checks=None, **kwargs):
                case.validate_response(
                    response,
                    excluded_checks=EXCLUDED,
                    transport_kwargs=kwargs or None,
                    recorder=self.recorder,  # the stateful checks read the earlier steps
                )

        # Hypothesis expects a state machine to start afresh; this one's server keeps what earlier
        # scenarios stored, so a replayed scenario may find other rules open and the run stops
        # with FlakyStrategyDefinition or FlakyReplay, raised bare or inside Hypothesis'
        # FlakyFailure group (hence except*). Schemathesis' own engine counts that run as
        # inconclusive and runs again; so does this loop (any other failure, and a group's other
        # members, still fail the test).
        runs, inconclusive, start = 0, 0, time.monotonic()
        while (elapsed := time.monotonic() - start) < STATEFUL_BUDGET_S or (
            elapsed < STATEFUL_CAP_S and _groups_missed(counts)
        ):
            runs += 1
            try:
                Links.run(settings=STATEFUL_SETTINGS)
            except* (FlakyReplay, FlakyStrategyDefinition):
                inconclusive += 1
    finally:
        client.__exit__(None, None, None)
    _report("stateful", counts)
    print(
        f"  {runs} runs of {STATEFUL_SETTINGS.max_examples} scenarios, {inconclusive} ended early"
    )
    assert not _groups_missed(counts), dict(counts)
