"""Metrics pinned to hand-computed cases, and the MS-TCN standards checked against a literal
transcription of MS-TCN's eval.py loops."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pickseg.metrics import boundary_errors, fraction_text, matched_labels, score, segment_marks, summarize
from pickseg.metrics.standard import edit_score, f1_at_k, f1_counts, frame_accuracy, levenshtein
from pickseg.types import Segment, Segmentation

RATE = 20.0


def seg(*spans, n=None):
    """seg(("pull", 0, 9), ("slide", 10, 19)) with inclusive ends."""
    n = n if n is not None else spans[-1][2] + 1
    return Segmentation([Segment(*s) for s in spans], n, RATE)


TRUTH = seg(("twist", 0, 39), ("tilt", 40, 69), ("pull", 70, 99))


def test_perfect_prediction_scores_everything_full():
    s = score(TRUTH, TRUTH)
    assert s["marks"] == [True, True, True]
    assert s["boundary_errors_s"] == [0.0, 0.0]
    assert s["exact_sequence"] is True
    assert s["frame_accuracy"] == 100.0 and s["edit"] == 100.0
    assert s["f1"] == {"10": 100.0, "25": 100.0, "50": 100.0}


def test_one_wrong_label():
    pred = seg(("twist", 0, 39), ("swing", 40, 69), ("pull", 70, 99))
    s = score(TRUTH, pred)
    assert s["marks"] == [True, False, True]
    assert s["matched"] == ["twist", "swing", "pull"]
    assert s["boundary_errors_s"] == [0.0, 0.0]  # boundaries are right, the label is not
    assert s["exact_sequence"] is False
    assert s["frame_accuracy"] == pytest.approx(70.0)
    assert s["edit"] == pytest.approx(100 * (1 - 1 / 3))
    # one substituted segment: tp=2, fp=1, fn=1 → P=R=2/3
    assert s["f1"]["50"] == pytest.approx(100 * 2 / 3)


@pytest.mark.parametrize("k", [1, 3, 7])
def test_shifted_boundary_error_is_k_over_rate(k):
    pred = seg(("twist", 0, 39 + k), ("tilt", 40 + k, 69), ("pull", 70, 99))
    errs = boundary_errors(TRUTH, pred)
    np.testing.assert_allclose(errs, [k / RATE, 0.0])
    assert segment_marks(TRUTH, pred) == [True, True, True]


def test_no_predicted_boundary_charges_distance_to_nearer_end():
    truth = seg(("pull", 0, 29), ("slide", 30, 79), ("tilt", 80, 99))
    pred = seg(("pull", 0, 99))
    np.testing.assert_allclose(boundary_errors(truth, pred), [30 / RATE, 20 / RATE])
    assert segment_marks(truth, pred) == [True, False, False]


def test_boundary_uses_nearest_predicted_boundary_not_pairing():
    truth = seg(("pull", 0, 49), ("slide", 50, 99))
    pred = seg(("pull", 0, 9), ("slide", 10, 47), ("tilt", 48, 60), ("slide", 61, 99))
    np.testing.assert_allclose(boundary_errors(truth, pred), [2 / RATE])


def test_over_segmentation_edit_and_f1_as_ms_tcn():
    truth = seg(("pull", 0, 29), ("slide", 30, 59))
    pred = seg(("pull", 0, 9), ("slide", 10, 19), ("pull", 20, 29), ("slide", 30, 59))
    s = score(truth, pred)
    assert s["edit"] == pytest.approx(50.0)  # distance 2 over max(4, 2)
    # greedy MS-TCN matching: pull[0,10) IoU 1/3 hits at 10 and 25 %, slide[30,60) IoU 1
    assert s["f1_counts"]["10"] == [2, 2, 0]
    assert s["f1_counts"]["50"] == [1, 3, 1]
    assert s["f1"]["10"] == pytest.approx(100 * 2 / 3)
    assert s["f1"]["50"] == pytest.approx(100 / 3)
    # Table II looks at single predicted segments: three 10-sample pieces tie over the first
    # true segment, one of them slide, so it is not recognised although pull covers 2/3
    assert s["marks"] == [False, True]


def test_max_overlap_tie_is_not_a_recognition():
    truth = seg(("pull", 0, 9))
    assert segment_marks(truth, seg(("pull", 0, 4), ("twist", 5, 9))) == [False]
    assert matched_labels(truth, seg(("pull", 0, 4), ("twist", 5, 9))) == ["twist"]
    assert segment_marks(truth, seg(("twist", 0, 4), ("pull", 5, 9))) == [False]
    assert segment_marks(truth, seg(("pull", 0, 5), ("twist", 6, 9))) == [True]
    # two tied segments that both carry the label (an unmerged run) still count
    assert segment_marks(truth, seg(("pull", 0, 4), ("pull", 5, 9))) == [True]


def test_max_overlap_uses_most_overlap_not_first_overlap():
    truth = seg(("tilt", 0, 9), ("pull", 10, 29))
    pred = seg(("tilt", 0, 11), ("slide", 12, 15), ("pull", 16, 29))
    assert segment_marks(truth, pred) == [True, True]


def test_mismatched_grids_are_refused():
    with pytest.raises(ValueError, match="samples"):
        score(TRUTH, seg(("pull", 0, 50)))


def test_fraction_text_truncates_like_table_ii():
    assert fraction_text(11, 56) == "11 / 56 (19%)"
    assert fraction_text(16, 56) == "16 / 56 (28%)"
    assert fraction_text(19, 43) == "19 / 43 (44%)"
    assert fraction_text(54, 56) == "54 / 56 (96%)"
    assert fraction_text(0, 0) == "0 / 0 (0%)"


def test_summarize_pools_counts_and_confusion():
    wrong = seg(("twist", 0, 39), ("swing", 40, 69), ("pull", 70, 99))
    shifted = seg(("twist", 0, 41), ("tilt", 42, 69), ("pull", 70, 99))
    summ = summarize([score(TRUTH, TRUTH), score(TRUTH, wrong), score(TRUTH, shifted)])
    assert summ["segments"] == 9 and summ["correct"] == 8
    assert summ["segments_text"] == "8 / 9 (88%)"
    assert summ["exact_sequences"] == 2
    assert summ["boundary_error_s"]["n"] == 6
    assert summ["boundary_error_s"]["median"] == 0.0
    assert summ["boundary_error_s"]["p90"] == pytest.approx(0.05)  # 5 zeros and one 0.1
    assert summ["frame_accuracy"] == pytest.approx(100 * (100 + 70 + 98) / 300)
    labels = summ["confusion"]["labels"]
    m = np.array(summ["confusion"]["matrix"])
    assert m[labels.index("tilt"), labels.index("swing")] == 1
    assert m[labels.index("tilt"), labels.index("tilt")] == 2
    assert m.sum() == 9


def test_summarize_of_nothing_has_no_numbers():
    summ = summarize([])
    assert summ["segments"] == 0 and summ["segment_accuracy"] is None
    assert summ["boundary_error_s"]["median"] is None


# --- MS-TCN eval.py, transcribed literally (reference for the vectorised code) -------------

def _ms_tcn_segments(frames):
    labels, starts, ends = [frames[0]], [0], []
    for i in range(1, len(frames)):
        if frames[i] != frames[i - 1]:
            labels.append(frames[i])
            starts.append(i)
            ends.append(i)
    ends.append(len(frames))
    return labels, starts, ends


def _ms_tcn_levenstein(p, y):
    d = np.zeros((len(p) + 1, len(y) + 1))
    d[:, 0] = np.arange(len(p) + 1)
    d[0, :] = np.arange(len(y) + 1)
    for j in range(1, len(y) + 1):
        for i in range(1, len(p) + 1):
            if y[j - 1] == p[i - 1]:
                d[i, j] = d[i - 1, j - 1]
            else:
                d[i, j] = min(d[i - 1, j] + 1, d[i, j - 1] + 1, d[i - 1, j - 1] + 1)
    return (1 - d[-1, -1] / max(len(p), len(y))) * 100


def _ms_tcn_f_score(recognized, ground_truth, overlap):
    p_label, p_start, p_end = _ms_tcn_segments(recognized)
    y_label, y_start, y_end = _ms_tcn_segments(ground_truth)
    tp = fp = 0
    hits = np.zeros(len(y_label))
    for j in range(len(p_label)):
        intersection = np.minimum(p_end[j], y_end) - np.maximum(p_start[j], y_start)
        union = np.maximum(p_end[j], y_end) - np.minimum(p_start[j], y_start)
        iou = (1.0 * intersection / union) * np.array([p_label[j] == y for y in y_label])
        idx = np.array(iou).argmax()
        if iou[idx] >= overlap and not hits[idx]:
            tp += 1
            hits[idx] = 1
        else:
            fp += 1
    return tp, fp, len(y_label) - sum(hits)


frames = st.lists(st.integers(0, 3), min_size=1, max_size=60)


@settings(max_examples=150, deadline=None)
@given(frames, frames, st.sampled_from([0.1, 0.25, 0.5]))
def test_edit_and_f1_match_ms_tcn(a, b, k):
    n = min(len(a), len(b))
    truth, pred = np.array(a[:n]), np.array(b[:n])
    y, _, _ = _ms_tcn_segments(list(truth))
    p, _, _ = _ms_tcn_segments(list(pred))
    assert edit_score(truth, pred) == pytest.approx(_ms_tcn_levenstein(p, y))
    assert f1_counts(truth, pred, k) == tuple(int(v) for v in _ms_tcn_f_score(list(pred), list(truth), k))
    assert 0.0 <= f1_at_k(truth, pred, k) <= 100.0
    assert frame_accuracy(truth, pred) == pytest.approx(100 * np.mean(truth == pred))


def test_levenshtein_basics():
    assert levenshtein("kitten", "sitting") == 3
    assert levenshtein([], [1, 2]) == 2
    assert levenshtein([1, 2, 3], [1, 2, 3]) == 0
