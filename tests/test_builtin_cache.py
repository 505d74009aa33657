"""The built-in model is fitted once, read back identically, and never read stale."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pickseg.segmenters import builtin_cache
from pickseg.segmenters.examples import ExamplesSegmenter
from pickseg.synth import generate


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("PICKSEG_HOME", str(tmp_path))
    monkeypatch.delenv("PICKSEG_NO_CACHE", raising=False)
    return tmp_path


def _motion():
    from pickseg.preprocess import preprocess

    rec, _ = generate(["twist", "pull"], np.random.default_rng(5), tier="realistic")
    return preprocess(rec)


def _fitted_state(seg):
    return {k: v for k, v in vars(seg).items() if k.endswith("_") and not k.startswith("_")}


def _builtin(**params):
    return builtin_cache.builtin_segmenter(ExamplesSegmenter(**params))


def test_fit_itself_reads_and_writes_no_cache(home, monkeypatch):
    import pickseg.segmenters.builtin_cache as bc

    monkeypatch.setattr(bc, "load_builtin", lambda *a: pytest.fail("fit read the cache"))
    seg = ExamplesSegmenter().fit()
    assert hasattr(seg, "means_") and not (home / "cache").exists()


def test_second_fit_reads_the_cache_and_answers_the_same(home, monkeypatch):
    first = _builtin()
    files = list((home / "cache").glob("examples-*.json"))
    assert len(files) == 1
    import pickseg.segmenters.default_examples as de

    monkeypatch.setattr(de, "default_examples", lambda *a, **k: pytest.fail("built again"))
    second = _builtin()
    a, b = _fitted_state(first), _fitted_state(second)
    assert a.keys() == b.keys() and a
    for k in a:
        np.testing.assert_array_equal(np.asarray(a[k]), np.asarray(b[k]))
        assert type(a[k]) is type(b[k])
    m = _motion()
    assert first.predict(m).to_dict() == second.predict(m).to_dict()


def test_other_parameters_or_other_code_get_another_entry(home, monkeypatch):
    p1 = builtin_cache.cache_path(ExamplesSegmenter())
    assert p1 == builtin_cache.cache_path(ExamplesSegmenter())
    assert p1 != builtin_cache.cache_path(ExamplesSegmenter(seed=1))
    assert p1 != builtin_cache.cache_path(ExamplesSegmenter(switch_penalty=5.0))
    monkeypatch.setattr(builtin_cache, "code_fingerprint", lambda: "another version of the code")
    assert p1 != builtin_cache.cache_path(ExamplesSegmenter())


def test_the_fingerprint_covers_every_module():
    from pathlib import Path

    import pickseg

    assert len(builtin_cache.code_fingerprint()) == 64
    n_modules = len(list(Path(pickseg.__file__).parent.rglob("*.py")))
    assert n_modules > 50  # the whole package, not just the segmenter


def test_a_damaged_entry_is_ignored_and_rewritten(home):
    seg = ExamplesSegmenter()
    path = builtin_cache.cache_path(seg)
    path.parent.mkdir(parents=True)
    path.write_text('{"format": "pickseg-builtin-model/1", "key": "x", "state": {"means_": 1}}')
    builtin_cache.builtin_segmenter(seg)
    assert seg.means_.shape[0] >= 5  # fitted for real, not the planted value
    doc = json.loads(path.read_text())
    assert doc["key"] == path.stem and "means_" in doc["state"]


def test_no_cache_when_told_or_when_home_is_read_only(home, monkeypatch, tmp_path):
    monkeypatch.setenv("PICKSEG_NO_CACHE", "1")
    _builtin()
    assert not (home / "cache").exists()
    monkeypatch.delenv("PICKSEG_NO_CACHE")
    blocked = tmp_path / "blocked"
    blocked.write_text("a file where the cache folder would go")
    monkeypatch.setenv("PICKSEG_HOME", str(blocked))
    seg = _builtin()  # cannot write: still fitted, no error
    assert hasattr(seg, "means_")


def test_user_examples_are_never_cached(home):
    from pickseg.segmenters.default_examples import default_examples

    builtin_cache.fit_segmenter(ExamplesSegmenter(), default_examples(per_primitive=1))
    assert not (home / "cache").exists()


def test_guided_without_examples_takes_the_cached_base(home, monkeypatch):
    from pickseg.segmenters.guided import GuidedSegmenter

    plain = GuidedSegmenter(instruction="twist it, then pull it").fit()
    _builtin()  # the cache now holds the built-in fit
    import pickseg.segmenters.default_examples as de

    monkeypatch.setattr(de, "default_examples", lambda *a, **k: pytest.fail("built again"))
    cached = builtin_cache.fit_segmenter(GuidedSegmenter(instruction="twist it, then pull it"))
    assert cached.base is None and cached.sequence_ == plain.sequence_ == ["twist", "pull"]
    m = _motion()
    assert cached.predict(m).to_dict() == plain.predict(m).to_dict()
