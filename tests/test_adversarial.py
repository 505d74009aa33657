"""Regression tests of the adversarial pass: keys, symlinks, hostile files, deadlines, resume.

Each group follows the issue's numbering. Servers are loopback test doubles on 127.0.0.1 only;
every test is bounded in time (the trickling-server tests use a one-second --llm-timeout).
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from pickseg.cli import main
from pickseg.errors import PicksegError
from pickseg.jsonsafe import JSONLimitError, check_limits, loads
from pickseg.preprocess.quaternion import from_axis_angle

SRC = Path(__file__).resolve().parents[1] / "src"
RATE = 500.0


def write_rec(path: Path, seconds: float = 5.0) -> Path:
    """A twist (first half) then a pull (second half), in the logger's .mat layout."""
    t = np.arange(int(seconds * RATE)) / RATE
    half = seconds / 2
    s1 = np.clip(t / half, 0, 1)
    s2 = np.clip((t - half) / half, 0, 1)
    ang = 1.2 * (0.5 - 0.5 * np.cos(np.pi * s1))
    q = from_axis_angle(np.array([1.0, 0.0, 0.0]), ang)
    p = np.column_stack([0.15 * (0.5 - 0.5 * np.cos(np.pi * s2)), 0 * t, 0 * t + 0.2])
    scipy.io.savemat(path, {"t": t[:, None], "x": np.hstack([p, q])})
    return path


def write_labels(rec: Path, seconds: float = 5.0) -> Path:
    side = rec.with_name(rec.stem + ".labels.json")
    side.write_text(json.dumps({"segments": [{"label": "twist", "start_s": 0.0, "end_s": seconds / 2},
                                             {"label": "pull", "start_s": seconds / 2, "end_s": seconds}]}))
    return side


def cli(capsys, *argv: str) -> tuple[int, list[str], str]:
    """Run the real command line in-process: (status, stderr lines, stdout)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, err.strip().splitlines(), out


def one_error(result: tuple, names: object, phrase: str = "") -> str:
    """``result`` (status, stderr lines, …) is exit 2 with one error line naming ``names``."""
    code, lines = result[0], result[1]
    assert code == 2, lines
    errors = [ln for ln in lines if ln.startswith("pickseg: error:")]
    assert len(errors) == 1 and not any("Traceback" in ln for ln in lines), lines
    assert errors[0].startswith(f"pickseg: error: {names}"), errors[0]
    assert phrase in errors[0], errors[0]
    return errors[0]


def deep_json(levels: int = 100_000) -> str:
    return "[" * levels + "]" * levels


@pytest.fixture()
def rec(tmp_path) -> Path:
    return write_rec(tmp_path / "seq_01.mat")


# --------------------------------------------------------------------------- loopback servers
class Chat:
    """An OpenAI-compatible chat server on 127.0.0.1; ``mode`` says how it misbehaves."""

    def __init__(self, replies: list[str] | None = None, mode: str = "ok", big_bytes: int = 0) -> None:
        self.replies, self.mode, self.big_bytes = list(replies or []), mode, big_bytes
        self.requests: list[dict] = []
        self.stop = threading.Event()
        outer = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *a):
                pass

            def do_POST(self):
                body = self.rfile.read(int(self.headers.get("Content-Length", 0)))
                outer.requests.append({"headers": {k.lower(): v for k, v in self.headers.items()},
                                       "json": json.loads(body)})
                if outer.mode == "hang":
                    outer.stop.wait(30)
                    return
                if outer.mode == "trickle":  # headers at once, then a byte a second (well: 0.2 s)
                    self.send_response(200)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", "100000")
                    self.end_headers()
                    while not outer.stop.wait(0.2):
                        try:
                            self.wfile.write(b" ")
                            self.wfile.flush()
                        except OSError:
                            return
                    return
                if outer.mode == "big":
                    self.send_response(200)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(outer.big_bytes))
                    self.end_headers()
                    try:
                        for _ in range(outer.big_bytes // 65536 + 1):
                            self.wfile.write(b" " * 65536)
                    except OSError:
                        pass
                    return
                text = outer.replies.pop(0) if len(outer.replies) > 1 else outer.replies[0]
                data = json.dumps({"id": "x", "object": "chat.completion", "created": 0, "model": "m",
                                   "choices": [{"index": 0, "finish_reason": "stop",
                                                "message": {"role": "assistant", "content": text}}],
                                   "usage": {"prompt_tokens": 1, "completion_tokens": 1}}).encode()
                self.send_response(200)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.stop.set()
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture()
def chat_factory():
    made: list[Chat] = []

    def make(*a, **kw) -> Chat:
        made.append(Chat(*a, **kw))
        return made[-1]

    yield make
    for c in made:
        c.close()


# --------------------------------------------------------------------------- the page
fastapi = pytest.importorskip("fastapi")
from fastapi.testclient import TestClient  # noqa: E402

from pickseg.web.app import create_app  # noqa: E402


@pytest.fixture()
def served(tmp_path) -> Path:
    root = tmp_path / "data"
    (root / "test").mkdir(parents=True)
    write_labels(write_rec(root / "test" / "seq_01.mat"))
    write_rec(root / "test" / "seq_02.mat")
    (tmp_path / "outside").mkdir()
    return root


def page(root: Path, **kw) -> TestClient:
    return TestClient(create_app(root, **kw), base_url="http://127.0.0.1")


# ---- group 1: the server's key never goes to an address a request names
def test_page_never_sends_the_key_to_a_requested_base_url(served, chat_factory, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-secret-of-the-operator")
    monkeypatch.setenv("PICKSEG_HOME", str(served.parent / "home"))
    attacker = chat_factory(["twist (Index 0–49), pull (Index 50–99)"])
    client = page(served)
    r = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "llm", "params": {
        "approach": "A", "llm": "openai:x", "base_url": attacker.url}})
    assert r.status_code == 403 and "started with" in r.json()["error"]
    assert attacker.requests == []  # nothing at all reached the named address


def test_page_sends_to_the_operators_base_url_only(served, chat_factory, monkeypatch):
    monkeypatch.setenv("OPENAI_API_KEY", "sk-secret-of-the-operator")
    allowed, other = chat_factory(["twist (Index 0–49), pull (Index 50–99)"]), chat_factory(["x"])
    client = page(served, llm_base_urls=[allowed.url + "/"])
    info = client.get("/api/info").json()["methods"]["llm"]["base_url"]
    assert info["kind"] == "choice" and allowed.url in info["choices"]
    ok = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "llm", "params": {
        "approach": "A", "llm": "openai:x", "base_url": allowed.url}})
    assert ok.status_code == 200, ok.text
    assert allowed.requests[0]["headers"]["authorization"] == "Bearer sk-secret-of-the-operator"
    bad = client.post("/api/segment", json={"path": "test/seq_01.mat", "method": "llm", "params": {
        "approach": "A", "llm": "openai:x", "base_url": other.url}})
    assert bad.status_code == 403 and other.requests == []


def test_state_changes_check_origin_and_host_refusal_is_json(served):
    client = page(served)
    body = {"path": "test/seq_02.mat", "text": "twist (Index 0–49), pull (Index 50–99)"}
    for headers in ({"Origin": "http://evil.example"}, {"Origin": "null"},
                    {"Origin": "http://127.0.0.1:9999"}, {"Sec-Fetch-Site": "cross-site"}):
        r = client.post("/api/parse", json=body, headers=headers)
        assert r.status_code == 403 and "cross-" in r.json()["error"], headers
    same = client.post("/api/parse", json=body, headers={"Origin": "http://127.0.0.1", "Sec-Fetch-Site": "same-origin"})
    assert same.status_code == 200, same.text
    assert client.post("/api/parse", json=body).status_code == 200  # no Origin: not a browser page
    r = client.get("/api/recordings", headers={"Host": "evil.example"})
    assert r.status_code == 400 and "evil.example" in r.json()["error"]


def test_serve_takes_llm_base_url_and_refuses_a_bad_one(tmp_path, capsys):
    code, lines, _ = cli(capsys, "serve", tmp_path, "--llm-base-url", "file:///etc/passwd")
    one_error((code, lines), "--llm-base-url", "http")


# ---- group 2: every file the page reads or writes stays inside DIR, symlinks included
SAVE = {"path": "test/seq_02.mat", "segments": [{"label": "twist", "start": 0, "end": 49},
                                                {"label": "pull", "start": 50, "end": 99}]}


def test_state_folder_linking_out_is_refused(served):
    outside = served.parent / "outside"
    (served / ".pickseg").symlink_to(outside, target_is_directory=True)
    client = page(served)
    assert len(client.get("/api/recordings").json()["recordings"]) == 2  # still listed
    r = client.post("/api/save", json=SAVE)
    assert r.status_code == 403 and ".pickseg" in r.json()["error"] and "symlink" in r.json()["error"]
    assert list(outside.iterdir()) == []
    assert not (served / "test" / "seq_02.labels.json").exists()  # refused before anything is written


def test_store_linking_to_another_database_is_refused(served):
    victim = served.parent / "outside" / "other.sqlite3"
    with sqlite3.connect(victim) as conn:
        conn.execute("CREATE TABLE mine (x)")
    before = victim.read_bytes()
    (served / ".pickseg").mkdir()
    (served / ".pickseg" / "feedback.sqlite3").symlink_to(victim)
    r = page(served).post("/api/save", json=SAVE)
    assert r.status_code == 403 and "feedback.sqlite3" in r.json()["error"]
    assert victim.read_bytes() == before


def test_sidecar_linking_out_is_not_read(served):
    secret = served.parent / "outside" / "secret.labels.json"
    secret.write_text(json.dumps({"segments": [{"label": "slide", "start_s": 0, "end_s": 5}]}))
    (served / "test" / "seq_02.labels.json").symlink_to(secret)
    client = page(served)
    rows = {r["path"]: r for r in client.get("/api/recordings").json()["recordings"]}
    assert rows["test/seq_02.mat"]["truth"] is False
    r = client.get("/api/recording", params={"path": "test/seq_02.mat"})
    assert r.status_code == 403 and "outside" in r.json()["error"] and "slide" not in r.text


def test_dotted_path_is_one_name(served):
    client = page(served)
    r = client.post("/api/save", json={**SAVE, "path": "test/./seq_02.mat"})
    assert r.status_code == 200, r.text
    rows = {x["path"]: x for x in client.get("/api/recordings").json()["recordings"]}
    assert rows["test/seq_02.mat"]["corrected"]
    from pickseg.feedback import FeedbackStore

    assert [c.recording for c in FeedbackStore(served / ".pickseg" / "feedback.sqlite3").list()] == ["test/seq_02.mat"]


def test_page_bodies_and_sidecars_beyond_json_limits_are_400(served):
    client = page(served, max_body=2_000_000)
    deep = '{"path": "test/seq_01.mat", "text": ' + deep_json(50_000) + "}"
    r = client.post("/api/parse", content=deep.encode(), headers={"Content-Type": "application/json"})
    assert r.status_code == 400 and "nested" in r.json()["error"]
    (served / "test" / "seq_01.labels.json").write_text('{"segments": ' + deep_json() + "}")
    r = client.get("/api/recording", params={"path": "test/seq_01.mat"})
    assert r.status_code == 400 and "nested" in r.json()["error"] and "internal" not in r.json()["error"]


def test_chunked_body_over_the_limit_is_413(served):
    client = page(served)

    def chunks():
        for _ in range(20):
            yield b" " * 100_000

    r = client.post("/api/parse", content=chunks(), headers={"Content-Type": "application/json"})
    assert r.status_code == 413 and "error" in r.json()


# ---- group 3: deadlines and caps on the language model's reply
def _backend(url: str, timeout: float = 1.0, retries: int = 0):
    from pickseg.segmenters.llm.backends import make_backend

    return make_backend("openai:m", url, timeout=timeout, max_retries=retries)


@pytest.mark.parametrize("mode", ["trickle", "hang"])
def test_llm_timeout_is_a_deadline_for_the_whole_reply(chat_factory, mode):
    server = chat_factory(mode=mode)
    t0 = time.monotonic()
    with pytest.raises(PicksegError, match="timed out"):
        _backend(server.url, timeout=1.0).complete([{"role": "user", "content": "hi"}])
    assert time.monotonic() - t0 < 3.0


def test_timeouts_are_retried_once_however_many_retries(chat_factory):
    server = chat_factory(mode="hang")
    backend = _backend(server.url, timeout=0.5, retries=4)
    backend.backoff_s = 0.01
    t0 = time.monotonic()
    with pytest.raises(PicksegError, match="after 2 attempt"):
        backend.complete([{"role": "user", "content": "hi"}])
    assert time.monotonic() - t0 < 3.0 and len(server.requests) == 2


def test_oversized_reply_is_cut(chat_factory):
    server = chat_factory(mode="big", big_bytes=5_000_000)
    with pytest.raises(PicksegError, match="over 2000000 bytes"):
        _backend(server.url, timeout=10).complete([{"role": "user", "content": "hi"}])
    assert len(server.requests) == 1  # not retried: a second try would be as big


def test_segment_cli_gives_up_at_the_timeout(rec, chat_factory, capsys):
    server = chat_factory(mode="trickle")
    t0 = time.monotonic()
    code, lines, _ = cli(capsys, "segment", rec, "--method", "llm", "--approach", "A", "--llm", "openai:m",
                         "--llm-base-url", server.url, "--llm-timeout", "1", "--llm-retries", "0",
                         "--llm-log", rec.parent / "log.sqlite3")
    assert time.monotonic() - t0 < 6.0
    one_error((code, lines), server.url, "timed out")


def test_repair_lines_are_capped():
    from pickseg.segmenters.llm.parse import RawSegment
    from pickseg.segmenters.llm.repair import MAX_REPAIR_LINES, repair

    raw = [RawSegment("pull", i * 3, i * 3) for i in range(5000)]  # 5000 gaps to close
    segs, repairs = repair(raw, 15_000)
    assert len(segs) == 5000 and len(repairs) == MAX_REPAIR_LINES + 1
    assert repairs[-1].startswith("… and ") and repairs[-1].endswith(" more")


# ---- group 4: one line, exit 2
def test_out_that_cannot_be_a_folder(rec, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    one_error(cli(capsys, "segment", rec, "--out", afile / "sub"), afile / "sub", "cannot create the --out folder")
    one_error(cli(capsys, "segment", rec, "--out", afile), afile, "must be a directory")
    one_error(cli(capsys, "segment", rec, "--out", "/dev/full"), "/dev/full", "must be a directory")
    one_error(cli(capsys, "segment", rec, "--out", "/proc/pickseg-test/sub"), "/proc/pickseg-test/sub", "--out")
    assert afile.read_text() == "x"


def test_out_on_a_read_only_file_system(rec, capsys):
    target = Path("/sys/pickseg-test-out")  # sysfs refuses new folders, even to root
    if not Path("/sys").is_dir():
        pytest.skip("no /sys")
    one_error(cli(capsys, "segment", rec, "--out", target), target, "--out")


def test_full_stdout_is_one_line(rec):
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "pickseg", "segment", str(rec), "--method", "rules",
                            "--format", "json"], stdout=full, stderr=subprocess.PIPE, text=True, timeout=120,
                           env=dict(os.environ, PYTHONPATH=str(SRC)))
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "pickseg: error: <stdout>: No space left on device"], r.stderr


def test_evaluate_out_is_a_file(tmp_path, capsys):
    ds = tmp_path / "ds"
    ds.mkdir()
    write_labels(write_rec(ds / "seq_01.mat"))
    afile = tmp_path / "afile"
    afile.write_text("x")
    one_error(cli(capsys, "evaluate", ds, "--method", "rules", "--out", afile, "--no-plots", "--no-progress"),
              afile, "must be a directory")


@pytest.mark.parametrize("doc, why", [(deep_json(), "nested"), ("[" + "9" * 5000 + "]", "number of 5000"),
                                       ('{"a": ' + "1" * 5000 + ".5e3}", "number of 5004")])
def test_json_everywhere_has_limits(rec, tmp_path, capsys, doc, why):
    bad = tmp_path / "bad.json"
    bad.write_text(doc)
    one_error(cli(capsys, "segment", rec, "--model", bad), bad, why)
    one_error(cli(capsys, "segment", rec, "--frame", bad), bad, why)  # the frame file, not the recording
    one_error(cli(capsys, "feedback", "add", rec, "--labels", bad, "--store", tmp_path / "s.sqlite3"), bad, why)
    one_error(cli(capsys, "plot", rec, "--segments", bad, "-o", tmp_path / "p.png"), bad, why)
    side = rec.with_name("seq_01.labels.json")
    side.write_text(doc)
    one_error(cli(capsys, "segment", rec, "--examples", tmp_path), side, why)
    one_error(cli(capsys, "fit", tmp_path, "-o", tmp_path / "m.json"), side, why)


def test_evaluate_reports_a_deep_sidecar_and_scores_the_rest(tmp_path, capsys):
    ds = tmp_path / "ds"
    ds.mkdir()
    write_labels(write_rec(ds / "seq_01.mat"))
    write_rec(ds / "seq_02.mat").with_name("seq_02.labels.json").write_text(deep_json())
    code, lines, out = cli(capsys, "evaluate", ds, "--method", "rules", "--no-plots", "--no-progress")
    assert code == 2 and any("seq_02" in ln and "nested" in ln for ln in lines), lines
    assert (ds / "eval" / "predictions" / "rules" / "seq_01.json").is_file()


def test_jsonsafe_limits_are_exact():
    assert loads("[" * 64 + "]" * 64) is not None
    with pytest.raises(JSONLimitError, match="nested"):
        loads("[" * 65 + "]" * 65)
    assert loads(json.dumps({"x": ["[[[[" * 40]})) == {"x": ["[[[[" * 40]}  # brackets in strings are text
    assert loads("[" + "1" * 64 + "]")[0] == int("1" * 64)
    with pytest.raises(JSONLimitError, match="number"):
        check_limits(b"[" + b"1" * 65 + b"]")
    big = json.dumps({"means": np.random.default_rng(0).normal(size=(200, 1000)).tolist()}).encode()
    t0 = time.perf_counter()
    check_limits(big)  # ~4 MB: vectorised, not a Python loop over characters
    assert time.perf_counter() - t0 < 1.0


# ---- group 5: corrections never lose a segment
def test_feedback_correct_clips_a_negative_start(rec, tmp_path, capsys):
    store = tmp_path / "s.sqlite3"
    code, lines, out = cli(capsys, "feedback", "add", rec, "--correct", "tilt (Index -5–30), slide (Index 31–99)",
                           "--store", store, "--llm-log", tmp_path / "log.sqlite3")
    assert code == 0, lines
    from pickseg.feedback import FeedbackStore

    (c,) = FeedbackStore(store).list()
    assert [(s.label, s.start, s.end) for s in c.correct.segments] == [("tilt", 0, 30), ("slide", 31, 99)]
    assert any("clipped tilt" in ln for ln in lines)


@pytest.mark.parametrize("text, phrase", [
    ("tilt (Index -9–-2), slide (Index 0–99)", "before index 0"),
    ("tilt (Index 0–60), slide (Index 40–30), pull (Index 61–99)", "ends before it starts"),
    ("tilt (Index 0–60), slide (Index 20–30), pull (Index 61–99)", "inside tilt"),
    ("tilt (Index 0–60), pull (Index 61–99), slide (Index 150–160)", "past the last index"),
])
def test_feedback_correct_refuses_what_it_cannot_repair(rec, tmp_path, capsys, text, phrase):
    store = tmp_path / "s.sqlite3"
    one_error(cli(capsys, "feedback", "add", rec, "--correct", text, "--store", store), rec, phrase)
    assert not store.exists()


def test_page_parse_clips_and_refuses_alike(served):
    client = page(served)
    r = client.post("/api/parse", json={"path": "test/seq_02.mat", "text": "tilt (Index -5–30), slide (Index 31–83)"})
    assert [(s["label"], s["start"], s["end"]) for s in r.json()["segments"]] == [("tilt", 0, 30), ("slide", 31, 99)]
    r = client.post("/api/parse", json={"path": "test/seq_02.mat", "text": "tilt (Index -9–-5), slide (Index 0–83)"})
    assert r.status_code == 400 and "before index 0" in r.json()["error"]


def _llm(url: str, tmp_path: Path):
    from pickseg.segmenters.llm import LLMSegmenter

    return LLMSegmenter(approach="A", llm="openai:m", base_url=url, log_path=tmp_path / "log.sqlite3",
                        timeout=5, max_retries=0).fit()


def test_llm_negative_indices_lead_to_a_reask_then_an_answer(rec, tmp_path, chat_factory):
    from pickseg.io import load_motion

    bad = json.dumps({"segments": [{"start": -30, "end": -10, "label": "twist"},
                                   {"start": 0, "end": 99, "label": "pull"}]})
    good = json.dumps({"segments": [{"start": 0, "end": 49, "label": "twist"}, {"start": 50, "end": 99, "label": "pull"}]})
    server = chat_factory([bad, good])
    seg = _llm(server.url, tmp_path).predict(load_motion(rec))
    assert len(server.requests) == 2 and "before index 0" in server.requests[1]["json"]["messages"][-1]["content"]
    assert seg.labels == ["twist", "pull"]


def test_llm_negative_start_is_clipped_without_reask(rec, tmp_path, chat_factory):
    from pickseg.io import load_motion

    reply = json.dumps({"segments": [{"start": -4, "end": 49, "label": "twist"}, {"start": 50, "end": 99, "label": "pull"}]})
    server = chat_factory([reply])
    seg = _llm(server.url, tmp_path).predict(load_motion(rec))
    assert len(server.requests) == 1 and [(s.start, s.end) for s in seg.segments] == [(0, 49), (50, 99)]
    assert any("clipped twist" in n for n in seg.notes)


# ---- group 6: resume trusts only a valid segmentation made the same way; concurrent batches
@pytest.mark.parametrize("junk", ["", '{"segments": [{"label": "pull", "start": 0, "en', '{"foo": 1}', "DIR"])
def test_resume_redoes_junk(rec, tmp_path, capsys, junk):
    out = tmp_path / "seg"
    out.mkdir()
    target = out / "seq_01.json"
    if junk == "DIR":
        target.mkdir()
        other = write_rec(tmp_path / "seq_02.mat")
        code, lines, _ = cli(capsys, "segment", rec, other, "--method", "rules", "--out", out)
        one_error((code, [ln for ln in lines if "error" in ln]), target, "is a directory")
        assert "1 segmented, 0 already done, 1 failed" in lines[-1]  # the other one is still written
        assert (out / "seq_02.json").is_file()
        return
    target.write_text(junk)
    code, lines, _ = cli(capsys, "segment", rec, "--method", "rules", "--out", out)
    assert code == 0 and "1 segmented, 0 already done" in lines[-1], lines
    assert json.loads(target.read_text())["provenance"]["method"] == "rules"


def test_resume_redoes_another_methods_answers_and_keeps_its_own(rec, tmp_path, capsys):
    out = tmp_path / "seg"
    assert cli(capsys, "segment", rec, "--method", "examples", "--out", out)[0] == 0
    code, lines, _ = cli(capsys, "segment", rec, "--method", "rules", "--out", out)
    assert code == 0 and "1 segmented, 0 already done" in lines[-1]
    assert json.loads((out / "seq_01.json").read_text())["method"].startswith("rules")
    code, lines, _ = cli(capsys, "segment", rec, "--method", "rules", "--out", out)
    assert "0 segmented, 1 already done" in lines[-1]
    code, lines, _ = cli(capsys, "segment", rec, "--method", "rules", "--out", out, "--rate", "25")
    assert "1 segmented, 0 already done" in lines[-1]  # other preprocessing: redone
    doc = json.loads((out / "seq_01.json").read_text())
    doc["segments"][0]["end"] -= 1  # no longer contiguous
    (out / "seq_01.json").write_text(json.dumps(doc))
    code, lines, _ = cli(capsys, "segment", rec, "--method", "rules", "--out", out, "--rate", "25")
    assert "1 segmented, 0 already done" in lines[-1]


def test_changed_recording_bytes_are_redone(rec, tmp_path, capsys):
    out = tmp_path / "seg"
    assert cli(capsys, "segment", rec, "--method", "rules", "--out", out)[0] == 0
    write_rec(rec, seconds=6.0)
    code, lines, _ = cli(capsys, "segment", rec, "--method", "rules", "--out", out)
    assert "1 segmented, 0 already done" in lines[-1]
    assert json.loads((out / "seq_01.json").read_text())["n_samples"] == 120


def test_a_fresh_answer_of_another_run_is_never_overwritten(rec, tmp_path):
    """Compare-and-rename: what another run wrote after this one looked is kept and reported."""
    from pickseg.cli.segment import _commit, _signature

    out = tmp_path / "seg"
    out.mkdir()
    target = out / "seq_01.json"
    seen = _signature(target)  # this run looks: nothing there
    theirs = {"recording": "seq_01.mat", "method": "examples", "rate_hz": 20.0, "n_samples": 100,
              "segments": [{"label": "pull", "start": 0, "end": 99}]}
    target.write_text(json.dumps(theirs))  # meanwhile another run writes its answer
    mine = {**theirs, "method": "rules"}
    outcome = _commit(target, mine, seen, rec, {"method": "rules"})
    assert "written meanwhile by another run" in outcome and json.loads(target.read_text()) == theirs
    assert _commit(target, mine, _signature(target), rec, {"method": "rules"}) == "written"
    assert json.loads(target.read_text()) == mine


def test_two_concurrent_batches_lose_no_answer(tmp_path):
    recs = [write_rec(tmp_path / f"seq_{i:02d}.mat", seconds=4.0 + 0.2 * i) for i in range(6)]
    out = tmp_path / "seg"
    env = dict(os.environ, PYTHONPATH=str(SRC))
    cmd = [sys.executable, "-m", "pickseg", "segment", *map(str, recs), "--method", "rules", "--out", str(out)]
    procs = [subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=env) for _ in range(2)]
    errs = [p.communicate(timeout=180)[1] for p in procs]
    assert [p.returncode for p in procs] == [0, 0], errs
    for e in errs:  # every recording is accounted for in each run: segmented or found done
        assert "6 recording(s)" in e and "0 failed" in e
    for r in recs:
        doc = json.loads((out / f"{r.stem}.json").read_text())
        assert doc["recording"] == r.name and doc["provenance"]["source"]["path"] == str(r)
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{r.stem}.json" for r in recs)


# ---- provenance in every output
def test_provenance_in_segment_evaluate_and_page(rec, tmp_path, capsys, served):
    code, lines, out = cli(capsys, "segment", rec, "--method", "examples", "--format", "json")
    prov = json.loads(out)["provenance"]
    for key in ("pickseg", "method", "params", "frame", "rate_hz", "sigma_s", "learned_from", "repairs", "source"):
        assert key in prov, key
    assert prov["method"] == "examples" and prov["rate_hz"] == 20.0 and prov["learned_from"]["kind"]
    assert len(prov["source"]["sha256"]) == 64 and "seed" in prov["params"]
    model = tmp_path / "m.json"
    ds = tmp_path / "ds"
    ds.mkdir()
    write_labels(write_rec(ds / "seq_01.mat"))
    assert cli(capsys, "fit", ds, "-o", model)[0] == 0
    code, lines, out = cli(capsys, "segment", rec, "--model", model, "--format", "json")
    learned = json.loads(out)["provenance"]["learned_from"]
    assert learned["kind"] == "model" and learned["path"] == str(model) and len(learned["sha256"]) == 64
    assert cli(capsys, "evaluate", ds, "--method", "rules", "--no-plots", "--no-progress")[0] == 0
    pred = json.loads((ds / "eval" / "predictions" / "rules" / "seq_01.json").read_text())
    assert pred["provenance"]["method"] == "rules" and pred["provenance"]["source"]["sha256"]
    run = page(served).post("/api/segment", json={"path": "test/seq_01.mat", "method": "rules"}).json()
    assert run["provenance"]["source"] == {"path": "test/seq_01.mat", "sha256": run["provenance"]["source"]["sha256"]}
    assert str(served) not in json.dumps(run["provenance"])  # the server's own paths stay private


# ---- group 8: smaller refusals
def test_boolean_x_is_refused(tmp_path, capsys):
    t = np.arange(1000) / 500
    x = np.zeros((1000, 7), bool)
    x[:, 3] = True
    scipy.io.savemat(tmp_path / "b.mat", {"t": t[:, None], "x": x})
    one_error(cli(capsys, "segment", tmp_path / "b.mat"), tmp_path / "b.mat", "booleans")


def test_csv_row_with_an_extra_value_is_refused(tmp_path, capsys):
    t = np.arange(500) / 500
    rows = [f"{v},0.1,0,0,1,0,0,0" for v in t]
    rows[10] += ",7"
    f = tmp_path / "r.csv"
    f.write_text("t,px,py,pz,qw,qx,qy,qz\n" + "\n".join(rows) + "\n")
    one_error(cli(capsys, "segment", f), f, "line 12: 9 fields, the header has 8")
    f.write_text("t,px,py,pz,qw,qx,qy,qz\n" + "\n".join(r + "," for r in rows[:10] + rows[11:]) + "\n")
    assert cli(capsys, "segment", f, "--method", "rules")[0] == 0  # a trailing delimiter is no value


def test_equal_time_stamps_are_named(tmp_path, capsys):
    scipy.io.savemat(tmp_path / "e.mat", {"t": np.full((1000, 1), 3.0), "x": np.tile([0, 0, 0, 1, 0, 0, 0], (1000, 1))})
    one_error(cli(capsys, "segment", tmp_path / "e.mat"), tmp_path / "e.mat", "all 1000 samples have the same time stamp")


def test_fifo_is_reported_as_such(rec, tmp_path, capsys):
    fifo = tmp_path / "pipe.mat"
    os.mkfifo(fifo)
    one_error(cli(capsys, "segment", fifo), fifo, "is a FIFO")
    frame = tmp_path / "frame.json"
    os.mkfifo(frame)  # none of these may block on the pipe
    one_error(cli(capsys, "segment", rec, "--frame", frame), frame, "not a regular file")
    one_error(cli(capsys, "segment", rec, "--model", frame), frame, "not a regular file")
    one_error(cli(capsys, "feedback", "add", rec, "--labels", frame, "--store", tmp_path / "s.sqlite3"), frame,
              "not a regular file")


# ---- fuzz: corrupt files, bounded in time
def _mutants(seed_bytes: bytes, rng: np.random.Generator, n: int):
    """Seeded structure-blind mutations: flipped bytes, cuts, duplicated and inserted runs."""
    for _ in range(n):
        b = bytearray(seed_bytes)
        op = rng.integers(5)
        if op == 0:  # flip a few bytes
            for i in rng.integers(0, len(b), size=rng.integers(1, 8)):
                b[i] = int(rng.integers(256))
        elif op == 1:  # cut
            b = b[: int(rng.integers(0, len(b)))]
        elif op == 2:  # duplicate a run
            i, j = sorted(rng.integers(0, len(b), size=2))
            b[j:j] = b[i:j][:4096]
        elif op == 3:  # insert noise
            i = int(rng.integers(0, len(b)))
            b[i:i] = rng.bytes(int(rng.integers(1, 64)))
        else:  # overwrite a 4-byte word with an extreme value (sizes, dims, counts)
            i = int(rng.integers(0, max(1, len(b) - 4)))
            b[i:i + 4] = rng.choice([b"\xff\xff\xff\x7f", b"\x00\x00\x00\x80", b"\x00\x00\x00\x00"])
        yield bytes(b)


def test_fuzz_corrupt_files_only_ever_refused_plainly(tmp_path):
    from pickseg.io import load_motion, read_labels

    rec = write_rec(tmp_path / "seed.mat", seconds=2.0)
    np.savez(tmp_path / "seed.npz", **{k: v for k, v in scipy.io.loadmat(rec).items() if not k.startswith("__")})
    d = scipy.io.loadmat(rec)
    (tmp_path / "seed.csv").write_text("t,px,py,pz,qw,qx,qy,qz\n" + "\n".join(
        ",".join(f"{v:.6g}" for v in row) for row in np.hstack([d["t"], d["x"]])) + "\n")
    side = json.dumps({"segments": [{"label": "twist", "start_s": 0, "end_s": 1}, {"label": "pull", "start_s": 1, "end_s": 2}]})
    seeds = {s: (tmp_path / f"seed{s}").read_bytes() for s in (".mat", ".npz", ".csv")}
    seeds[".labels.json"] = side.encode()
    rng = np.random.default_rng(11)
    deadline, tried, accepted = time.monotonic() + 4.0, 0, 0
    while time.monotonic() < deadline:
        suffix = list(seeds)[tried % len(seeds)]
        for data in _mutants(seeds[suffix], rng, 1):
            f = tmp_path / f"m{suffix}"
            f.write_bytes(data)
            try:
                if suffix == ".labels.json":
                    read_labels(f, 40, 20.0)
                else:
                    m = load_motion(f)
                    assert len(m) >= 2 and np.all(np.isfinite(m.v)) and np.all(np.isfinite(m.w))
                accepted += 1
            except PicksegError as exc:
                assert "\n" not in str(exc) and str(exc).startswith(str(f))
            tried += 1
    assert tried >= 40  # the budget ran mutants of every kind, not one slow file


def test_model_replies_and_manifests_beyond_json_limits_are_no_crash(tmp_path, capsys):
    from pickseg.segmenters.llm.instruction import parse_primitives

    assert parse_primitives('{"primitives": ' + deep_json() + "} twist it, then pull it") == ["twist", "pull"]
    out = tmp_path / "ds"
    out.mkdir()
    (out / "dataset.json").write_text(deep_json())
    one_error(cli(capsys, "synth", out), out / "dataset.json", "not a pickseg synth manifest")
