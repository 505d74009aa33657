"""--parse-with-llm: the language model reads the sentence; the built-in parser is the fallback."""

from __future__ import annotations

import pytest
from _chat_server import FakeServer

from pickseg.segmenters import get_segmenter


@pytest.fixture
def server(tmp_path, monkeypatch):
    monkeypatch.setenv("PICKSEG_HOME", str(tmp_path))
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-123")
    s = FakeServer()
    yield s
    s.close()


def guided(server, text):
    return get_segmenter("guided", instruction=text, llm="openai:test-model", base_url=server.url)


def test_the_models_reading_of_the_sentence_is_used(server):
    server.reply('{"primitives": ["tilt", "pull"]}')
    g = guided(server, "bend it over a little, then draw it towards you").fit()
    assert g.sequence_ == ["tilt", "pull"]
    request = server.requests[0]["json"]
    assert "draw it towards you" in request["messages"][-1]["content"]
    assert request["response_format"]["type"] in ("json_schema", "json_object")


def test_the_answer_is_cached(server):
    server.reply('{"primitives": ["twist", "pull"]}')
    guided(server, "give it a quarter turn and pull").fit()
    guided(server, "give it a quarter turn and pull").fit()
    assert len(server.requests) == 1


def test_an_answer_naming_no_primitive_falls_back_to_the_parser(server):
    server.reply("I am not sure what you mean.")
    g = guided(server, "rotate it, then yank it").fit()
    assert g.sequence_ == ["twist", "pull"]


def test_segment_many_recordings_with_an_llm_overlaps_requests(server, tmp_path):
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    from pickseg.synth import generate
    from pickseg.synth.dataset import write_demo

    for i, labels in enumerate((["twist", "pull"], ["tilt", "slide"], ["swing", "pull"])):
        rec, truth = generate(labels, seed=i, tier="clean")
        write_demo(tmp_path / "in" / f"r{i}.mat", rec, truth, "mat")
    server.reply("twist (Index 0–30), pull (Index 31–9999)")
    src = Path(__file__).resolve().parents[1] / "src"
    env = dict(os.environ, PYTHONPATH=str(src))
    r = subprocess.run([sys.executable, "-m", "pickseg", "segment", str(tmp_path / "in"), "--method", "llm",
                        "--approach", "A", "--llm", "openai:test-model", "--llm-base-url", server.url,
                        "--llm-concurrency", "3", "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert len(server.requests) == 3
    for i in range(3):
        doc = json.loads((tmp_path / "out" / f"r{i}.json").read_text())
        assert [s["label"] for s in doc["segments"]] == ["twist", "pull"]
        assert doc["segments"][-1]["end"] == doc["n_samples"] - 1  # the index past the end was clipped
