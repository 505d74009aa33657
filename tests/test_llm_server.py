"""The LLM segmenter against a real OpenAI-compatible HTTP server on 127.0.0.1.

The server (tests/_chat_server.py) is http.server from the standard library: it answers
/v1/chat/completions from a script of replies and records every request it receives.
"""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from _chat_server import FakeServer, completion
from _examples import single_primitive_examples

from pickseg.errors import PicksegError
from pickseg.segmenters.llm import LLMSegmenter
from pickseg.segmenters.llm.backends import make_backend
from pickseg.types import Motion, Segment, Segmentation

TABLE_I_PULL = "Translation along x-axis, without significant rotation"


@pytest.fixture
def server():
    s = FakeServer()
    yield s
    s.close()


@pytest.fixture(autouse=True)
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("PICKSEG_HOME", str(tmp_path))
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-123")
    return tmp_path


def motion_of(label: str, n: int, rng) -> Motion:
    v = rng.normal(0, 0.002, (n, 3))
    w = rng.normal(0, 0.01, (n, 3))
    s = np.sin(np.linspace(0, np.pi, n))
    axis = {"pull": (0, None), "slide": (1, None), "swing": (1, 2), "tilt": (None, 1),
            "twist": (None, 0)}[label]
    if axis[0] is not None:
        v[:, axis[0]] += 0.15 * s
    if axis[1] is not None:
        w[:, axis[1]] += 1.0 * s
    return Motion(np.arange(n) / 20.0, v, w, 20.0)


@pytest.fixture
def train():
    rng = np.random.default_rng(1)
    return single_primitive_examples(motion_of, rng, (60, 90))


@pytest.fixture
def target():
    rng = np.random.default_rng(2)
    parts = [motion_of("twist", 63, rng), motion_of("tilt", 50, rng), motion_of("pull", 58, rng)]
    return Motion(np.arange(171) / 20.0, np.vstack([p.v for p in parts]),
                  np.vstack([p.w for p in parts]), 20.0)


def seg(server, approach="C", train=(), **kw):
    kw.setdefault("max_retries", 2)
    s = LLMSegmenter(approach=approach, llm="openai:test-model", base_url=server.url, **kw)
    return s.fit(train)


PAPER = "twist (Index 0–62), tilt (Index 63–112), pull (Index 113–170)"


def test_paper_text_reply_becomes_contiguous_segmentation_and_key_is_bearer(server, train, target):
    server.reply("Here is the segmentation:\n" + PAPER + "\nHope this helps.")
    out = seg(server, "C", train).predict(target)
    assert [(s.label, s.start, s.end) for s in out.segments] == [
        ("twist", 0, 62), ("tilt", 63, 112), ("pull", 113, 170)]
    assert out.method == "llm:C:openai:test-model"
    req = server.requests[0]
    assert req["path"] == "/v1/chat/completions"
    assert req["headers"]["authorization"] == "Bearer sk-test-123"
    assert req["json"]["model"] == "test-model"
    assert req["json"]["response_format"]["type"] == "json_schema"
    assert not req["json"].get("stream")  # one plain reply: slow token streams are never asked for


def test_json_reply_with_defects_is_repaired_and_reported(server, train, target):
    server.reply(json.dumps({"segments": [{"label": "pull", "start": 120, "end": 400},
                                          {"label": "twist", "start": 0, "end": 60}]}))
    out = seg(server, "C", train).predict(target)
    assert [(s.label, s.start, s.end) for s in out.segments] == [("twist", 0, 119), ("pull", 120, 170)]
    assert any("clipped pull" in n for n in out.notes)
    assert any("sorted" in n for n in out.notes)
    assert any("closed the gap 61–119" in n for n in out.notes)


@pytest.mark.parametrize("approach, explains, examples", [
    ("A", True, False), ("B", False, True), ("C", True, True)])
def test_request_content_per_approach(server, train, target, approach, explains, examples):
    server.reply(PAPER)
    seg(server, approach, train).predict(target)
    msgs = server.requests[0]["json"]["messages"]
    system = msgs[0]["content"]
    assert (TABLE_I_PULL in system) is explains
    assert ("Example 1: pull" in system) is examples
    assert ("Example 25: twist" in system) is examples
    assert msgs[-1]["role"] == "user" and "171 samples:\n" in msgs[-1]["content"]


def test_429_with_retry_after_is_retried(server, target):
    server.error(429, {"Retry-After": "1"}).reply(PAPER)
    t0 = time.perf_counter()
    out = seg(server, "A").predict(target)
    assert time.perf_counter() - t0 >= 0.95  # waited as the server asked
    assert len(server.requests) == 2 and out.labels == ["twist", "tilt", "pull"]


def test_500_is_retried_with_backoff_then_gives_up(server, target):
    server.error(500).reply(PAPER)
    backend = make_backend("openai:test-model", server.url, max_retries=2, backoff_s=0.01)
    assert backend.complete([{"role": "user", "content": "hi"}]).text == PAPER
    assert len(server.requests) == 2
    server.script[:] = [(503, {"error": {"message": "down"}}, None, 0.0)]
    with pytest.raises(PicksegError, match="HTTP 503 after 3 attempt"):
        backend.complete([{"role": "user", "content": "hi"}])
    assert len(server.requests) == 5


def test_timeout_is_retried(server):
    server.reply(PAPER, delay=1.5).reply(PAPER)
    backend = make_backend("openai:test-model", server.url, timeout=0.4, max_retries=1, backoff_s=0.01)
    assert backend.complete([{"role": "user", "content": "hi"}]).text == PAPER
    server.script[:] = [(200, completion(PAPER), None, 1.5)]
    with pytest.raises(PicksegError, match="timed out"):
        backend.complete([{"role": "user", "content": "hi"}])


def test_malformed_json_body_fails_cleanly(server):
    server.reply("", raw=b"{this is not json")
    backend = make_backend("openai:test-model", server.url, max_retries=1, backoff_s=0.01)
    with pytest.raises(PicksegError, match="malformed"):
        backend.complete([{"role": "user", "content": "hi"}])
    assert len(server.requests) == 2


def test_server_without_json_schema_steps_down_to_json_object_then_text(server, target, home):
    server.error(400, message="response_format json_schema is not supported")
    server.error(400, message="response_format json_object is not supported").reply(PAPER)
    out = seg(server, "A").predict(target)
    sent = [r["json"].get("response_format", {}).get("type") for r in server.requests]
    assert sent == ["json_schema", "json_object", None]
    assert server.requests[1]["json"]["response_format"]["schema"]["required"] == ["segments"]
    assert out.n_samples == 171 and len(server.requests) == 3
    seg(server, "A", no_cache=True, train=()).predict(target)  # a new backend tries again from the top
    from pickseg.segmenters.llm.log import CallLog

    assert CallLog(home / "llm-log.sqlite3").recent(2)[1].params["sent"]["response_format"] == "text"


def test_downgrade_is_remembered_by_the_backend(server):
    server.error(400, message="Unsupported value: 'response_format.type' json_schema").reply(PAPER)
    backend = make_backend("openai:test-model", server.url, max_retries=0)
    schema = {"type": "object"}
    backend.complete([{"role": "user", "content": "hi"}], schema=schema)
    backend.complete([{"role": "user", "content": "again"}], schema=schema)
    assert [r["json"]["response_format"]["type"] for r in server.requests] == [
        "json_schema", "json_object", "json_object"]


def test_llama_cpp_python_style_500_naming_response_format_is_not_retried_as_transient(server, target):
    # llama-cpp-python's server answers a json_schema response_format with HTTP 500 and this text
    server.error(500, message="1 validation error: {'loc': ('body', 'response_format', 'type'), "
                              "'msg': \"Input should be 'text' or 'json_object'\"}").reply(PAPER)
    t0 = time.perf_counter()
    out = seg(server, "A").predict(target)
    assert time.perf_counter() - t0 < 0.9  # no back-off sleep
    assert [r["json"]["response_format"]["type"] for r in server.requests] == ["json_schema", "json_object"]
    assert out.labels == ["twist", "tilt", "pull"]


def test_server_refusing_seed_is_asked_without_it(server):
    server.error(400, message="Unrecognized request argument supplied: seed").reply(PAPER)
    backend = make_backend("openai:test-model", server.url, max_retries=0)
    reply = backend.complete([{"role": "user", "content": "hi"}], schema={"type": "object"}, seed=7)
    assert reply.text == PAPER and reply.extra["sent"] == {"response_format": "json_schema", "seed": False}
    assert server.requests[0]["json"]["seed"] == 7
    assert "seed" not in server.requests[1]["json"]
    assert server.requests[1]["json"]["response_format"]["type"] == "json_schema"  # kept


def test_server_ignoring_response_format_with_fenced_json_in_prose(server, target):
    fenced = ("Sure! Looking at the series, here is my answer:\n```json\n"
              + json.dumps({"segments": [{"label": "twist", "start": 0, "end": 62},
                                         {"label": "pull", "start": 63, "end": 170}]})
              + "\n```\nThe twist comes first because w_1 dominates.")
    server.reply(fenced)
    out = seg(server, "A").predict(target)
    assert [(s.label, s.start, s.end) for s in out.segments] == [("twist", 0, 62), ("pull", 63, 170)]
    assert out.notes == []


def test_content_null_with_reasoning_content_is_read(server, target, home):
    body = completion("")
    body["choices"][0]["message"] = {"role": "assistant", "content": None,
                                     "reasoning_content": "Thinking... final: " + PAPER}
    server.reply("", raw=json.dumps(body).encode())
    out = seg(server, "A").predict(target)
    assert out.labels == ["twist", "tilt", "pull"]
    from pickseg.segmenters.llm.log import CallLog

    call = CallLog(home / "llm-log.sqlite3").recent(1)[0]
    assert call.params["sent"]["answer_from"] == "reasoning_content" and PAPER in call.response


def test_wrong_model_name_is_one_clear_line(server, target):
    server.error(404, message="The model `gpt-5-nano` does not exist")
    with pytest.raises(PicksegError) as err:
        seg(server, "A").predict(target)
    msg = str(err.value)
    assert "\n" not in msg and "HTTP 404" in msg and "'test-model'" in msg and "`base_url`" in msg
    assert "does not exist" in msg and len(server.requests) == 1  # not retried


def test_401_names_openai_api_key(server, target, monkeypatch):
    server.script.append((401, {"detail": "Invalid API key"}, None, 0.0))  # FastAPI's shape
    with pytest.raises(PicksegError, match=r"HTTP 401.*OPENAI_API_KEY was refused.*Invalid API key"):
        seg(server, "A").predict(target)
    monkeypatch.delenv("OPENAI_API_KEY")
    with pytest.raises(PicksegError, match="no key was sent: set OPENAI_API_KEY"):
        seg(server, "A", no_cache=True).predict(target)
    assert len(server.requests) == 2
    assert server.requests[1]["headers"]["authorization"] == "Bearer sk-no-key-required"


def test_cli_connection_refused_names_the_base_url(tmp_path, capsys):
    import socket

    from pickseg.cli import main
    from pickseg.synth import generate
    from pickseg.synth.dataset import write_demo

    with socket.socket() as sock:  # a port nobody listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    rec, truth = generate(["twist", "pull"], seed=3, tier="clean")
    path = tmp_path / "rec.mat"
    write_demo(path, rec, truth, "mat")
    url = f"http://127.0.0.1:{port}/v1"
    rc = main(["segment", str(path), "--method", "llm", "--approach", "A", "--llm", "openai:m",
               "--llm-base-url", url, "--llm-retries", "0"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1, err
    assert err[0].startswith(f"pickseg: error: {url}: could not connect (connection refused)")
    assert "--llm-base-url" in err[0] and "Traceback" not in err[0]


def test_invalid_answer_is_asked_again_then_fails(server, target):
    server.reply("I cannot tell.").reply(PAPER)
    out = seg(server, "A").predict(target)
    assert out.labels == ["twist", "tilt", "pull"]
    retry = server.requests[1]["json"]["messages"]
    assert retry[-2] == {"role": "assistant", "content": "I cannot tell."}
    assert "not a valid segmentation" in retry[-1]["content"]
    server.script[:] = [(200, completion("push (Index 0–170)"), None, 0.0)]
    with pytest.raises(PicksegError, match="unknown label.*'push'"):
        seg(server, "A", no_cache=True).predict(target)


def test_log_answers_identical_request_without_http(server, target, home):
    server.reply(PAPER)
    first = seg(server, "A").predict(target)
    assert len(server.requests) == 1
    s2 = seg(server, "A")
    second = s2.predict(target)
    assert len(server.requests) == 1  # answered from the log
    assert second.segments == first.segments and s2.usage_["cached"] == 1
    seg(server, "A", no_cache=True).predict(target)
    assert len(server.requests) == 2
    from pickseg.segmenters.llm.log import CallLog

    calls = CallLog(home / "llm-log.sqlite3").recent(10)
    assert [c.cached for c in calls] == [False, True, False]
    assert calls[-1].prompt_tokens == 100 and TABLE_I_PULL in calls[-1].messages[0]["content"]


def test_predict_many_keeps_order_with_concurrency(server, train):
    server.reply(PAPER)
    rng = np.random.default_rng(5)
    motions = [motion_of(lab, n, rng) for lab, n in [("pull", 171), ("twist", 180), ("tilt", 200)]]
    outs = seg(server, "A", concurrency=3).predict_many(motions)
    assert [o.n_samples for o in outs] == [171, 180, 200]
    assert all(o.segments[-1].end == o.n_samples - 1 for o in outs)
    assert len(server.requests) == 3


def test_base_url_from_environment(server, monkeypatch, target):
    monkeypatch.setenv("OPENAI_BASE_URL", server.url)
    server.reply(PAPER)
    out = LLMSegmenter(approach="A", llm="openai:test-model").predict(target)
    assert out.labels == ["twist", "tilt", "pull"] and len(server.requests) == 1


def test_feedback_protocol_corrects_validation_and_scores_the_rest(server, train, target):
    from functools import partial

    from pickseg.segmenters.llm.protocol import feedback_protocol

    server.reply(PAPER)
    truth = Segmentation([Segment("twist", 0, 80), Segment("pull", 81, 170)], 171, 20.0)
    tests = [(f"seq_{i:02d}.mat", target, truth) for i in range(1, 7)]
    make = partial(LLMSegmenter, llm="openai:test-model", base_url=server.url, no_cache=True)
    preds = feedback_protocol(make, train, tests)
    assert sorted(preds) == ["seq_02.mat", "seq_03.mat", "seq_04.mat", "seq_06.mat"]
    assert all(p.method == "llm:feedback:openai:test-model" for p in preds.values())
    first, last = server.requests[0]["json"]["messages"][0]["content"], server.requests[-1]["json"]["messages"][0]["content"]
    assert "Your past mistakes" not in first  # validation runs are approach C
    assert last.count("Your answer: " + PAPER) == 2  # seq_01 and seq_05 corrected
    assert "Correct answer: twist (Index 0–80), pull (Index 81–170)" in last
    assert len(server.requests) == 6


@pytest.mark.parametrize("option, value, message", [
    ("--llm-max-tokens", "0", "must be a positive integer, got 0"),
    ("--llm-retries", "-3", "must be 0 or more, got -3"),
    ("--llm-timeout", "-1", "must be a positive number of seconds, got -1"),
    ("--llm-concurrency", "0", "must be a positive integer, got 0"),
    ("--llm-context", "0", "must be a positive integer, got 0"),
    ("--llm-max-tokens", "many", "'many' is not an integer"),
    ("--approach", "A,B", "segment takes one approach"),
])
def test_cli_refuses_nonsense_llm_options(tmp_path, capsys, option, value, message):
    from pickseg.cli import main

    with pytest.raises(SystemExit) as exit_:  # argparse refuses it before anything runs
        main(["segment", str(tmp_path / "rec.mat"), "--method", "llm", option, value])
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2 and len(err) == 1, err
    assert err[0].startswith(f"pickseg: error: argument {option}: ") and message in err[0]


def test_llm_options_accept_sensible_values():
    import argparse

    from pickseg.cli.methods import add_method_args, params_from_args, several_from_args

    p = argparse.ArgumentParser()
    add_method_args(p, "evaluate", several=True)
    args = p.parse_args(["--approach", "A,B", "--llm-retries", "0", "--llm-timeout", "2.5",
                         "--llm-max-tokens", "1", "--llm-concurrency", "1"])
    assert several_from_args("llm", "approach", args) == ["A", "B"]
    params = params_from_args("llm", args)
    assert (params["max_retries"], params["timeout"], params["max_tokens"], params["concurrency"]) == (0, 2.5, 1, 1)


def test_feedback_protocol_keeps_dotted_names_apart(server, train, target):
    from functools import partial

    from pickseg.segmenters.llm.protocol import feedback_protocol

    server.reply(PAPER)
    truth = Segmentation([Segment("twist", 0, 80), Segment("pull", 81, 170)], 171, 20.0)
    tests = [(f"run.{i}.mat", target, truth) for i in range(1, 5)]
    make = partial(LLMSegmenter, llm="openai:test-model", base_url=server.url, no_cache=True)
    preds = feedback_protocol(make, train, tests, validation=("run.1", "run.3.MAT"))
    assert sorted(preds) == ["run.2.mat", "run.4.mat"]
    assert server.requests[-1]["json"]["messages"][0]["content"].count("Your answer: " + PAPER) == 2


# --- a user's own vocabulary --------------------------------------------------------------------
OWN = {"pull": "reach_out", "slide": "shift_left", "swing": "wave", "tilt": "nod", "twist": "screw_in"}


def _own_names(examples):
    from pickseg.segmenters.base import Example

    return [Example(ex.motion, Segmentation([Segment(OWN[s.label], s.start, s.end) for s in ex.truth.segments],
                                            ex.truth.n_samples, ex.truth.rate_hz)) for ex in examples]


@pytest.mark.parametrize("approach", ["B", "C"])
def test_approaches_b_and_c_list_the_examples_own_labels_and_answer_in_them(server, train, target, approach):
    server.reply("screw_in (Index 0–62), nod (Index 63–112), reach_out (Index 113–170)")
    out = seg(server, approach, _own_names(train)).predict(target)
    assert out.labels == ["screw_in", "nod", "reach_out"]
    request = server.requests[0]["json"]
    system = request["messages"][0]["content"]
    assert "each one of: nod, reach_out, screw_in, shift_left, wave (a span that is none of them is labelled none)" in system
    assert "where LABEL is nod, reach_out, screw_in, shift_left, wave or none." in system
    assert "Example 1: nod" in system and "Example 25: wave" in system
    assert not any(name in system for name in ("pull", "twist", "tilt")) and TABLE_I_PULL not in system
    schema = json.dumps(request.get("response_format", {}))
    assert '"enum": ["nod", "reach_out", "screw_in", "shift_left", "wave", "none"]' in schema
    if approach == "C":  # Table I describes none of them: said, not silently dropped
        assert any("Table I's characteristics describe none" in n for n in out.notes)


def test_approach_a_stays_table_one_whatever_the_examples_are_called(server, train, target):
    server.reply(PAPER)
    llm = seg(server, "A", _own_names(train))
    assert llm.vocabulary_ == ("pull", "slide", "swing", "tilt", "twist")
    out = llm.predict(target)
    system = server.requests[0]["json"]["messages"][0]["content"]
    assert "each one of: pull, slide, swing, tilt, twist." in system and TABLE_I_PULL in system
    assert "reach_out" not in system and out.labels == ["twist", "tilt", "pull"]


def test_an_answer_outside_the_own_vocabulary_is_asked_again(server, train, target):
    server.reply("twist (Index 0–170)").reply("screw_in (Index 0–170)")
    out = seg(server, "B", _own_names(train)).predict(target)
    assert out.labels == ["screw_in"]
    retry = server.requests[1]["json"]["messages"][-1]["content"]
    assert "unknown label(s) 'twist'" in retry
    assert "using only the labels nod, reach_out, screw_in, shift_left, wave, none." in retry


def test_whole_labelled_sequences_are_shown_in_the_answers_form(server, target):
    from pickseg.segmenters.base import Example

    rng = np.random.default_rng(4)
    parts = [motion_of("twist", 40, rng), motion_of("pull", 40, rng)]
    m = Motion(np.arange(80) / 20.0, np.vstack([p.v for p in parts]), np.vstack([p.w for p in parts]), 20.0)
    truth = Segmentation([Segment("screw_in", 0, 39), Segment("none", 40, 44), Segment("reach_out", 45, 79)], 80, 20.0)
    server.reply("screw_in (Index 0–100), reach_out (Index 101–170)")
    out = seg(server, "B", [Example(m, truth)]).predict(target)
    assert out.labels == ["screw_in", "reach_out"]
    system = server.requests[0]["json"]["messages"][0]["content"]
    assert "Example recordings, each a sequence of primitives, labelled with its segmentation" in system
    assert "Example 1: screw_in (Index 0–39), none (Index 40–44), reach_out (Index 45–79)" in system
