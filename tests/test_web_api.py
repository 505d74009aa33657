"""The page's HTTP API without a browser: confinement, limits, errors, what is written.

Uses a small dataset (three train recordings, two test sequences) written with scipy.io.savemat
in the logger's layout, plus an outside directory that symlinks try to reach.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.io

pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from pickseg.web.app import create_app  # noqa: E402
from pickseg.web.paths import PathRefused, Root  # noqa: E402

RATE = 500.0


def _rot(axis: int, angle: np.ndarray) -> np.ndarray:
    q = np.zeros((len(angle), 4))
    q[:, 0] = np.cos(angle / 2)
    q[:, 1 + axis] = np.sin(angle / 2)
    return q


def _write(path: Path, parts: list[tuple[str, float]]) -> None:
    """A recording of primitives in sequence: pull = +x translation, twist = rotation about x."""
    ts, ps, qs, t0, p0, a0 = [], [], [], 0.0, np.zeros(3), 0.0
    for label, dur in parts:
        t = np.arange(int(dur * RATE)) / RATE
        s = 0.5 - 0.5 * np.cos(np.pi * t / dur)  # smooth 0 → 1
        p = np.tile(p0, (len(t), 1))
        ang = np.full(len(t), a0)
        if label == "pull":
            p[:, 0] += 0.15 * s
        else:
            ang = a0 + 1.2 * s
        ts.append(t0 + t), ps.append(p), qs.append(_rot(0, ang))
        t0, p0, a0 = t0 + dur, p[-1], ang[-1]
    t = np.concatenate(ts)[:, None]
    scipy.io.savemat(path, {"t": t, "x": np.hstack([np.vstack(ps), np.vstack(qs)])})
    spans, start = [], 0.0
    for label, dur in parts:
        spans.append({"label": label, "start_s": start, "end_s": start + dur})
        start += dur
    path.with_name(path.stem + ".labels.json").write_text(json.dumps({"segments": spans}))


@pytest.fixture()
def data(tmp_path) -> Path:
    root = tmp_path / "data"
    (root / "train").mkdir(parents=True)
    (root / "test").mkdir()
    for i in range(2):
        _write(root / "train" / f"pull_{i}.mat", [("pull", 2.0)])
        _write(root / "train" / f"twist_{i}.mat", [("twist", 2.0)])
    _write(root / "test" / "seq_01.mat", [("twist", 2.0), ("pull", 2.5)])
    _write(root / "test" / "seq_02.mat", [("pull", 2.0), ("twist", 2.0)])
    (root / "test" / "seq_02.labels.json").unlink()  # one recording without ground truth
    outside = tmp_path / "outside"
    outside.mkdir()
    _write(outside / "secret.mat", [("pull", 1.0)])
    (root / "test" / "leak.mat").symlink_to(outside / "secret.mat")
    (root / "linkdir").symlink_to(outside, target_is_directory=True)
    return root


@pytest.fixture()
def client(data) -> TestClient:
    return TestClient(create_app(data, max_body=10_000), base_url="http://127.0.0.1")


def tree(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in root.rglob("*")
            if p.is_file() and not p.is_symlink()}


@pytest.mark.parametrize("rel", [
    "../outside/secret.mat",                 # plain traversal
    "test/../../outside/secret.mat",         # traversal inside the path
    "/etc/passwd",                           # absolute
    "%2e%2e/outside/secret.mat",             # percent-encoded traversal
    "%252e%252e%252foutside/secret.mat",     # double-encoded
    "..%2Foutside%2Fsecret.mat",             # encoded separator
    "test/leak.mat",                         # a file symlink out of DIR
    "linkdir/secret.mat",                    # a directory symlink out of DIR
    "test\\..\\..\\outside\\secret.mat",     # backslashes
    "test/seq_01.mat\x00.png",               # NUL byte
])
def test_traversal_is_refused(client, data, rel):
    r = client.get("/api/recording", params={"path": rel})
    assert r.status_code in (400, 403), r.text
    assert "error" in r.json() and "secret" not in json.dumps(r.json().get("t", ""))
    with pytest.raises(PathRefused):
        Root(data).resolve(rel)


def test_traversal_refused_on_writes_too(client, data, tmp_path):
    outside = tree(tmp_path / "outside")
    body = {"path": "../outside/secret.mat", "segments": [{"label": "pull", "start": 0, "end": 19}]}
    for rel in ("../outside/secret.mat", "test/leak.mat", "linkdir/secret.mat", "/" + str(tmp_path / "outside/secret.mat")):
        r = client.post("/api/save", json={**body, "path": rel})
        assert r.status_code == 403 and "error" in r.json(), rel
    assert tree(tmp_path / "outside") == outside
    assert not (data / ".pickseg").exists()


def test_root_resolves_inside_and_keeps_literal_names(data):
    root = Root(data)
    assert root.resolve("test/seq_01.mat") == (data / "test" / "seq_01.mat").resolve()
    assert root.resolve("./test//seq_01.mat") == (data / "test" / "seq_01.mat").resolve()
    with pytest.raises(PathRefused) as exc:
        root.resolve("test/none.mat")
    assert exc.value.status == 404


def test_list_shows_status_and_hides_symlinks_out(client):
    rows = {r["path"]: r for r in client.get("/api/recordings").json()["recordings"]}
    assert "test/leak.mat" not in rows and not any(p.startswith("linkdir") for p in rows)
    assert rows["test/seq_01.mat"]["truth"] and not rows["test/seq_02.mat"]["truth"]
    assert set(rows) == {"train/pull_0.mat", "train/pull_1.mat", "train/twist_0.mat",
                         "train/twist_1.mat", "test/seq_01.mat", "test/seq_02.mat"}
    assert all(r["methods"] == [] and not r["corrected"] for r in rows.values())


def test_recording_payload_is_normalised(client):
    d = client.get("/api/recording", params={"path": "test/seq_01.mat"}).json()
    n = d["n_samples"]
    assert n == len(d["t"]) == 90 and d["rate_hz"] == 20.0
    lin = np.array([d["channels"][c] for c in ("p_1", "p_2", "p_3")])
    ang = np.array([d["channels"][c] for c in ("w_1", "w_2", "w_3")])
    assert np.abs(lin).max() == pytest.approx(1.0) and np.abs(ang).max() == pytest.approx(1.0)
    assert np.argmax(np.abs(ang[0])) < n / 2 < np.argmax(np.abs(lin[0]))  # twist then pull
    assert [s["label"] for s in d["truth"]["segments"]] == ["twist", "pull"]


def test_segment_save_writes_only_sidecar_and_store(client, data):
    before = tree(data)
    run = client.post("/api/segment", json={"path": "test/seq_02.mat", "method": "rules"}).json()
    assert run["key"] and run["segments"][0]["start"] == 0 and run["segments"][-1]["end"] == 79
    assert tree(data) == before  # running a method writes nothing
    listed = {r["path"]: r for r in client.get("/api/recordings").json()["recordings"]}
    assert listed["test/seq_02.mat"]["methods"] == [run["key"]]

    segs = [{"label": "pull", "start": 0, "end": 41}, {"label": "twist", "start": 42, "end": 79}]
    r = client.post("/api/save", json={"path": "test/seq_02.mat", "segments": segs, "base": run["key"]})
    assert r.status_code == 200, r.text
    after = tree(data)
    changed = {k for k in after if after[k] != before.get(k)}
    assert changed == {"test/seq_02.labels.json", ".pickseg/feedback.sqlite3"}
    side = json.loads(after["test/seq_02.labels.json"])
    assert [(s["label"], s["start_s"]) for s in side["segments"]] == [("pull", 0.0), ("twist", 2.1)]

    from pickseg.feedback.store import FeedbackStore

    (c,) = FeedbackStore(data / ".pickseg" / "feedback.sqlite3").list()
    assert c.recording == "test/seq_02.mat" and c.approach == run["key"]
    assert c.model_answer == run["text"] and c.correct.labels == ["pull", "twist"]
    assert c.velocity.shape == (80, 6)
    listed = {r["path"]: r for r in client.get("/api/recordings").json()["recordings"]}
    assert listed["test/seq_02.mat"]["corrected"] and listed["test/seq_02.mat"]["truth"]


@pytest.mark.parametrize("segs, needle", [
    ([{"label": "pull", "start": 0, "end": 40}, {"label": "twist", "start": 45, "end": 79}], "contiguous"),
    ([{"label": "pull", "start": 0, "end": 50}], "last segment ends"),
    ([{"label": "wig gle", "start": 0, "end": 79}], "may hold only letters"),
    ([], "no segments"),
])
def test_invalid_corrections_are_refused(client, data, segs, needle):
    before = tree(data)
    r = client.post("/api/save", json={"path": "test/seq_02.mat", "segments": segs})
    assert r.status_code == 400 and needle in r.json()["error"]
    assert tree(data) == before


def test_text_form_is_parsed_and_repaired(client):
    r = client.post("/api/parse", json={"path": "test/seq_01.mat", "text": "twist (Index 0–39), pull (Index 40–200)"})
    d = r.json()
    assert [(s["label"], s["start"], s["end"]) for s in d["segments"]] == [("twist", 0, 39), ("pull", 40, 89)]
    assert any("clipped" in n for n in d["notes"])
    r = client.post("/api/parse", json={"path": "test/seq_01.mat", "text": "no segments here"})
    assert r.status_code == 400 and "cannot read" in r.json()["error"]


def test_method_parameters_are_checked(client):
    for body, needle in [
        ({"method": "magic"}, "unknown method"),
        ({"method": "rules", "params": {"x": "1"}}, "no parameter"),
        ({"method": "llm", "params": {"approach": "Z"}}, "one of A, B, C, feedback"),
        ({"method": "guided"}, "needs a sentence"),
    ]:
        r = client.post("/api/segment", json={"path": "test/seq_01.mat", **body})
        assert r.status_code == 400 and needle in r.json()["error"], r.text


def test_guided_and_examples_rerun(client):
    g = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "guided",
                                          "params": {"instruction": "twist it and then pull it"}}).json()
    assert [s["label"] for s in g["segments"]] == ["twist", "pull"]
    e = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "examples"})
    assert e.status_code == 200 and e.json()["segments"][-1]["end"] == 89


def test_limits_and_request_hygiene(client):
    big = {"path": "test/seq_01.mat", "text": "x" * 20_000}
    r = client.post("/api/parse", json=big)
    assert r.status_code == 413 and "error" in r.json()
    r = client.post("/api/parse", content=b"path=a", headers={"Content-Type": "application/x-www-form-urlencoded"})
    assert r.status_code == 415  # a cross-site form post cannot reach the API
    r = client.get("/api/recordings", headers={"Host": "evil.example"})
    assert r.status_code == 400  # DNS rebinding: only the served host name is answered
    r = client.post("/api/save", content=b"{not json", headers={"Content-Type": "application/json"})
    assert r.status_code == 422 and "error" in r.json()
    for name in ("../app.py", "index.html", "paths.py"):
        assert client.get(f"/static/{name}").status_code == 404
    r = client.get("/")
    assert r.status_code == 200 and "Content-Security-Policy" in r.headers
    assert client.get("/static/plotly.min.js").status_code == 200


def test_bad_recording_is_a_message_not_a_trace(client, data):
    (data / "test" / "broken.mat").write_bytes(b"not a mat file")
    r = client.get("/api/recording", params={"path": "test/broken.mat"})
    assert r.status_code == 400
    msg = r.json()["error"]
    assert msg.startswith("test/broken.mat") and "Traceback" not in msg and str(data) not in msg
    r = client.get("/api/recording", params={"path": "test/seq_01.labels.json"})
    assert r.status_code == 400 and "not a recording" in r.json()["error"]


def test_evaluate_returns_report_and_boxplot(client, data):
    before = tree(data)
    r = client.post("/api/evaluate", json={"methods": [{"method": "rules"}]})
    assert r.status_code == 200, r.text
    d = r.json()
    assert "seq_01" in d["report_md"] and d["boxplot_png"].startswith("data:image/png;base64,")
    assert d["metrics"] and d["methods"] == ["rules"]
    assert tree(data) == before  # evaluation leaves nothing in DIR


def test_serve_command_prints_address_and_answers(data):
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    proc = subprocess.Popen([sys.executable, "-m", "pickseg", "serve", str(data), "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert line.startswith(f"pickseg: serving {data} at http://127.0.0.1:")
        url = line.split(" at ")[1].strip()
        import httpx

        r = httpx.get(url + "api/recordings", timeout=10)
        assert r.status_code == 200 and len(r.json()["recordings"]) == 6
    finally:
        proc.terminate()
        proc.wait(10)


def test_serve_command_refuses_bad_input(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "src")}
    r = subprocess.run([sys.executable, "-m", "pickseg", "serve", str(tmp_path / "nope")],
                       capture_output=True, text=True, env=env, timeout=30)
    assert r.returncode == 2 and r.stderr.strip() == f"pickseg: error: {tmp_path / 'nope'}: not a directory"
    r = subprocess.run([sys.executable, "-m", "pickseg", "serve", "--help"], capture_output=True, text=True,
                       env=env, timeout=30)
    assert r.returncode == 0 and "examples:" in r.stdout and "--port" in r.stdout


class _FakeChat:
    """An OpenAI-compatible /v1/chat/completions on 127.0.0.1 answering in the paper's text form."""

    def __init__(self, answer: str) -> None:
        import threading
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

        self.requests: list[dict] = []
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_POST(self):
                outer.requests.append(json.loads(self.rfile.read(int(self.headers["Content-Length"]))))
                body = json.dumps({
                    "id": "x", "object": "chat.completion", "created": 0, "model": "fake",
                    "choices": [{"index": 0, "finish_reason": "stop", "message": {"role": "assistant", "content": answer}}],
                    "usage": {"prompt_tokens": 10, "completion_tokens": 5, "total_tokens": 15}}).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(body)))
                self.end_headers()
                self.wfile.write(body)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.httpd.shutdown()


def test_llm_rerun_keeps_its_log_inside_dir(data, tmp_path, monkeypatch):
    home = tmp_path / "home"
    monkeypatch.setenv("PICKSEG_HOME", str(home))
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test")
    fake = _FakeChat("twist (Index 0–37), pull (Index 38–89)")
    # the page may name only a chat server the operator started it with
    client = TestClient(create_app(data, max_body=10_000, llm_base_urls=[fake.url]), base_url="http://127.0.0.1")
    try:
        r = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "llm", "params": {
            "approach": "A", "llm": "openai:fake", "base_url": fake.url}})
    finally:
        fake.close()
    assert r.status_code == 200, r.text
    d = r.json()
    assert [(s["label"], s["start"], s["end"]) for s in d["segments"]] == [("twist", 0, 37), ("pull", 38, 89)]
    assert d["key"].startswith("llm:A") and len(fake.requests) == 1
    assert (data / ".pickseg" / "llm-log.sqlite3").is_file() and not home.exists()
    for params, needle in [({"llm": "local:/etc/passwd"}, "'local'"), ({"llm": "openai:x", "base_url": "file:///x"}, "http")]:
        r = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "llm", "params": params})
        assert r.status_code == 400 and needle in r.json()["error"]
