"""The estimator contract every registered method keeps (as aeon's test_all_segmenters does).

Each method of ``segmenters.REGISTRY`` is built, fitted and asked here, the llm one against a
scripted chat server on 127.0.0.1 (tests/_chat_server.py). Adding a method to the registry
without adding it to ``KWARGS`` fails ``test_every_registered_method_is_checked``.
"""

from __future__ import annotations

import builtins
import inspect
import pickle
import sqlite3

import pytest
from _chat_server import FakeServer

from pickseg.preprocess import preprocess
from pickseg.segmenters import REGISTRY, Segmenter, clone
from pickseg.synth import generate
from pickseg.types import LABELS, Example, Segmentation

METHODS = sorted(REGISTRY)


def _example(labels: list[str], seed: int) -> Example:
    rec, spans = generate(labels, seed=seed, tier="clean")
    motion = preprocess(rec)
    return Example(motion, Segmentation.from_times(spans, len(motion), motion.rate_hz))


@pytest.fixture(scope="module")
def train() -> list[Example]:
    return [_example([label], seed=i) for i, label in enumerate(LABELS)]


@pytest.fixture(scope="module")
def motion():
    return _example(["twist", "pull"], seed=11).motion


@pytest.fixture(scope="module")
def server(motion):
    s = FakeServer()
    cut = len(motion) // 2
    s.reply(f"twist (Index 0–{cut - 1}), pull (Index {cut}–{len(motion) - 1})")
    yield s
    s.close()


@pytest.fixture(autouse=True)
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("PICKSEG_HOME", str(tmp_path))
    monkeypatch.setenv("OPENAI_API_KEY", "sk-test-123")
    monkeypatch.delenv("OPENAI_BASE_URL", raising=False)


def KWARGS(name: str, server, tmp_path) -> dict:
    """Parameters each method is built with here (some differ from the defaults, to be seen)."""
    return {
        "rules": {"switch_penalty": 5.0},
        "examples": {"seed": 3, "augment": 2},
        "guided": {"sequence": ["twist", "pull"], "seed": 3},
        "llm": {"approach": "A", "llm": "openai:test-model", "base_url": server.url,
                "log_path": str(tmp_path / "llm-log.sqlite3"), "max_retries": 0},
    }[name]


def build(name, server, tmp_path) -> Segmenter:
    return REGISTRY[name].estimator(**KWARGS(name, server, tmp_path))


def test_every_registered_method_is_checked(server, tmp_path):
    for name in REGISTRY:
        assert KWARGS(name, server, tmp_path) is not None


@pytest.mark.parametrize("name", METHODS)
def test_param_specs_match_the_signature(name):
    method = REGISTRY[name]
    sig = inspect.signature(method.estimator.__init__).parameters
    names = [k for k in sig if k != "self"]
    assert [p.name for p in method.params] == names  # every parameter specified, in order
    assert all(sig[k].kind is not inspect.Parameter.VAR_KEYWORD for k in sig)  # no **kwargs
    for p in method.params:
        assert p.default == sig[p.name].default and p.help, p.name
        if p.flag or p.page:
            assert p.type is not None, p.name  # settable from text
        if p.choices and p.default is not None:
            assert p.default in p.choices, p.name
    assert method.estimator.name == name


@pytest.mark.parametrize("name", METHODS)
def test_init_stores_parameters_and_does_no_work(name, server, tmp_path):
    kwargs = KWARGS(name, server, tmp_path)
    before = len(server.requests)
    seg = REGISTRY[name].estimator(**kwargs)
    params = seg.get_params()
    assert all(params[k] is v for k, v in kwargs.items())  # stored unchanged, under their names
    assert len(server.requests) == before and not any(tmp_path.iterdir())  # no calls, no files


@pytest.mark.parametrize("name", METHODS)
def test_get_and_set_params(name, server, tmp_path):
    seg = build(name, server, tmp_path)
    params = seg.get_params()
    assert list(params) == [p.name for p in REGISTRY[name].params]
    assert seg.set_params(**params) is seg and seg.get_params() == params
    with pytest.raises(ValueError, match="no parameter 'not_a_parameter'"):
        seg.set_params(not_a_parameter=1)


@pytest.mark.parametrize("name", METHODS)
def test_repr_shows_the_changed_parameters(name, server, tmp_path):
    cls = REGISTRY[name].estimator
    assert repr(cls()) == f"{cls.__name__}()"
    text = repr(build(name, server, tmp_path))
    assert text.startswith(f"{cls.__name__}(") and all(f"{k}=" in text for k in KWARGS(name, server, tmp_path))


@pytest.mark.parametrize("name", METHODS)
def test_fit_predict_and_clone(name, server, tmp_path, train, motion):
    seg = build(name, server, tmp_path)
    assert seg.fit(train) is seg
    pred = seg.predict(motion)
    assert isinstance(pred, Segmentation) and pred.n_samples == len(motion)
    assert pred.segments[0].start == 0 and pred.segments[-1].end == len(motion) - 1
    assert all(a.end + 1 == b.start for a, b in zip(pred.segments, pred.segments[1:]))
    assert {s.label for s in pred.segments} <= set(LABELS)
    copy = clone(seg)
    assert type(copy) is type(seg) and copy is not seg
    assert repr(copy) == repr(seg)
    learned = {k for k in vars(seg) if k.endswith("_") and not k.startswith("_")}
    fresh = {k for k in vars(build(name, server, tmp_path)) if k.endswith("_")}
    assert not (learned - fresh) & set(vars(copy))  # what fit learned is not copied
    assert copy.fit(train).predict(motion).segments == pred.segments  # deterministic


@pytest.mark.parametrize("name", METHODS)
def test_fit_reads_no_files(name, server, tmp_path, train, monkeypatch):
    build(name, server, tmp_path).fit(train)  # imports done

    def refuse(*a, **k):
        raise AssertionError("fit opened a file")

    seg = build(name, server, tmp_path)
    monkeypatch.setattr(builtins, "open", refuse)
    monkeypatch.setattr(sqlite3, "connect", refuse)
    seg.fit(train)
    monkeypatch.undo()
    assert not (tmp_path / "feedback.sqlite3").exists()


@pytest.mark.parametrize("name", METHODS)
def test_fitted_segmenter_pickles(name, server, tmp_path, train, motion):
    seg = build(name, server, tmp_path).fit(train)
    first = seg.predict(motion)
    again = pickle.loads(pickle.dumps(seg))
    assert type(again) is type(seg) and again.get_params().keys() == seg.get_params().keys()
    assert again.predict(motion).segments == first.segments
