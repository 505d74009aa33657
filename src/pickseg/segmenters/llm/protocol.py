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
from ...types import Motion, Segmentation
from ..base import Example

VALIDATION = ("seq_01", "seq_05", "seq_10", "seq_14", "seq_16")


def _stem(name: str) -> str:
    return Path(name).name.split(".")[0]


def feedback_protocol(
    make_segmenter: Callable[..., object],
    train: Sequence[Example],
    tests: Sequence[tuple[str, Motion, Segmentation]],
    validation: Sequence[str] = VALIDATION,
) -> dict[str, Segmentation]:
    """Predictions of the feedback approach for every non-validation test recording.

    ``make_segmenter(approach=..., corrections=...)`` builds an LLM segmenter (e.g. a
    ``functools.partial`` of :class:`LLMSegmenter` with the backend options); ``tests`` are
    ``(name, motion, truth)``. Validation names match by stem (``seq_01`` matches ``seq_01.mat``).
    """
    wanted = {_stem(v) for v in validation}
    val = [t for t in tests if _stem(t[0]) in wanted]
    rest = [t for t in tests if _stem(t[0]) not in wanted]
    first = make_segmenter(approach="C", corrections=[]).fit(train)
    corrections = []
    for name, motion, truth in val:
        answer = first.predict_detailed(motion).answer
        corrections.append(Correction.from_motion(motion, truth, model_answer=answer, approach="C",
                                                  recording=name))
    learner = make_segmenter(approach="feedback", corrections=corrections).fit(train)
    predictions = learner.predict_many([m for _, m, _ in rest])
    return {name: seg for (name, _, _), seg in zip(rest, predictions)}
