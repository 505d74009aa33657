"""The paper's feedback experiment: correct five validation sequences, score the other fifteen.

Approach C segments the starred sequences of Table II (1, 5, 10, 14, 16); each answer and its
ground truth become a :class:`~pickseg.feedback.Correction`; approach "feedback" then segments
the remaining recordings with those corrections in its prompt. Only those are returned, so the
score is over the 43 segments the paper counts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Sequence

from ...feedback import Correction
from ...io.dataset import RECORDING_SUFFIXES
from ...types import Example, Motion, Segmentation

VALIDATION = ("seq_01", "seq_05", "seq_10", "seq_14", "seq_16")


def recording_stem(name: str) -> str:
    """The name without its folder and recording suffix (.mat/.csv/.npz, any case); other dots stay.

    ``data/run.1.MAT`` → ``run.1``, ``run.1`` → ``run.1``, so ``run.1`` and ``run.2`` stay apart.
    """
    base = Path(str(name)).name
    suffix = Path(base).suffix
    return base[: -len(suffix)] if suffix and suffix.lower() in RECORDING_SUFFIXES else base


def in_validation(name: str, validation: Sequence[str]) -> bool:
    """Whether recording ``name`` is one of ``validation`` (both compared by :func:`recording_stem`)."""
    return recording_stem(name) in {recording_stem(v) for v in validation}


def feedback_protocol(
    make_segmenter: Callable[..., object],
    train: Sequence[Example],
    tests: Sequence[tuple[str, Motion, Segmentation]],
    validation: Sequence[str] = VALIDATION,
) -> dict[str, Segmentation]:
    """Predictions of the feedback approach for every non-validation test recording.

    ``make_segmenter(approach=..., corrections=...)`` builds an LLM segmenter (e.g. a
    ``functools.partial`` of :class:`LLMSegmenter` with the backend options); ``tests`` are
    ``(name, motion, truth)``. Validation names match by :func:`recording_stem` (``seq_01`` matches ``seq_01.mat``).
    """
    val = [t for t in tests if in_validation(t[0], validation)]
    rest = [t for t in tests if not in_validation(t[0], validation)]
    first = make_segmenter(approach="C", corrections=[]).fit(train)
    corrections = []
    for name, motion, truth in val:
        answer = first.predict_detailed(motion).answer
        corrections.append(Correction.from_motion(motion, truth, model_answer=answer, approach="C",
                                                  recording=name))
    learner = make_segmenter(approach="feedback", corrections=corrections).fit(train)
    predictions = learner.predict_many([m for _, m, _ in rest])
    return {name: seg for (name, _, _), seg in zip(rest, predictions)}
