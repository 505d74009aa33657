"""--parse-with-llm: the language model reads the sentence; the built-in parser is the fallback."""

from __future__ import annotations

import pytest
from test_llm_server import FakeServer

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
