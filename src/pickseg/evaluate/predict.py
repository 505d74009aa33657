"""Predicting many recordings with one fitted segmenter: serially, over a process pool, or
as one batch when the segmenter runs its own concurrency (the LLM's ``predict_many``).

Every result is ``(prediction, info)`` or ``(None, error text)``: one bad recording never stops
the others. ``info`` records seconds and, for segmenters that expose ``usage_``, the calls and
tokens that recording cost.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from ..errors import PicksegError
from ..segmenters.base import Segmenter
from ..types import Segmentation
from .data import Case


def usage_of(seg: object) -> dict | None:
    """Numeric counters a segmenter exposes as ``usage_`` (LLM calls, tokens), if any."""
    usage = getattr(seg, "usage_", None)
    if usage is None:
        return None
    if not isinstance(usage, dict):
        usage = vars(usage) if hasattr(usage, "__dict__") else {}
    return {k: v for k, v in usage.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}


def _usage_delta(before: dict | None, after: dict | None) -> dict | None:
    if after is None:
        return None
    before = before or {}
    return {k: v - before.get(k, 0) for k, v in after.items()}


def predict_one(seg: Segmenter, case: Case) -> tuple[Segmentation, dict]:
    """Predict one case; return the prediction and run info (seconds, usage of this call)."""
    before = usage_of(seg)
    t0 = time.perf_counter()
    pred = seg.predict(case.motion)
    info: dict = {"elapsed_s": round(time.perf_counter() - t0, 4)}
    usage = _usage_delta(before, usage_of(seg))
    if usage is not None:
        info["usage"] = usage
    return checked(pred, case), info


def checked(pred: object, case: Case) -> Segmentation:
    if not isinstance(pred, Segmentation):
        raise TypeError(f"predict returned {type(pred).__name__}, not a Segmentation")
    if pred.n_samples != len(case.motion):
        raise ValueError(f"prediction covers {pred.n_samples} samples, the motion {len(case.motion)}")
    return pred


_WORKER_SEGMENTER: Segmenter | None = None


def _init_worker(seg: Segmenter) -> None:
    global _WORKER_SEGMENTER
    _WORKER_SEGMENTER = seg


def _worker_predict(case: Case) -> tuple[Segmentation, dict]:
    assert _WORKER_SEGMENTER is not None
    return predict_one(_WORKER_SEGMENTER, case)


def error_text(exc: BaseException) -> str:
    if isinstance(exc, PicksegError):
        return exc.message
    return f"{type(exc).__name__}: {exc}"


def progress_bar(total: int, desc: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="rec", file=sys.stderr, disable=not enabled or total == 0
                or not getattr(sys.stderr, "isatty", lambda: False)(),
                leave=False, dynamic_ncols=True)


def _pool(jobs: int, seg: Segmenter) -> ProcessPoolExecutor:
    # fork keeps the parent's imports (and test-defined segmenters) available to workers
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context(method),
                               initializer=_init_worker, initargs=(seg,))


def _predict_batch(seg: Segmenter, todo: list[Case]) -> dict[str, tuple]:
    """A segmenter with ``predict_many`` (the LLM) runs its own concurrency over the batch.

    Usage is shared out evenly over the batch; if the batch fails, each case is retried alone
    so that only the culprit is reported.
    """
    before = usage_of(seg)
    t0 = time.perf_counter()
    try:
        preds = seg.predict_many([c.motion for c in todo])
    except Exception:  # noqa: BLE001 - find the failing recording(s) one by one
        return _predict_serial(seg, todo)
    n = max(1, len(todo))
    info: dict = {"elapsed_s": round((time.perf_counter() - t0) / n, 4)}
    usage = _usage_delta(before, usage_of(seg))
    if usage is not None:
        info["usage"] = {k: v / n for k, v in usage.items()}
    results = {}
    for case, pred in zip(todo, preds):
        try:
            results[case.name] = (checked(pred, case), dict(info))
        except (TypeError, ValueError) as exc:
            results[case.name] = (None, error_text(exc))
    return results


def _predict_serial(seg: Segmenter, todo: list[Case], bar=None) -> dict[str, tuple]:
    results: dict[str, tuple] = {}
    for case in todo:
        try:
            results[case.name] = predict_one(seg, case)
        except Exception as exc:  # noqa: BLE001 - one bad recording must not stop the rest
            results[case.name] = (None, error_text(exc))
        if bar is not None:
            bar.update()
    return results


def predict_cases(seg: Segmenter, todo: list[Case], jobs: int, bar) -> dict[str, tuple]:
    """name → (prediction, info) or (None, error text): batched, pooled or serial."""
    if callable(getattr(seg, "predict_many", None)):
        results = _predict_batch(seg, todo)
        bar.update(len(todo))
        return results
    if jobs <= 1 or len(todo) <= 1:
        return _predict_serial(seg, todo, bar)
    results: dict[str, tuple] = {}
    with _pool(min(jobs, len(todo)), seg) as pool:
        futures = {pool.submit(_worker_predict, case): case for case in todo}
        for fut in as_completed(futures):
            case = futures[fut]
            try:
                results[case.name] = fut.result()
            except Exception as exc:  # noqa: BLE001 - includes a worker that died
                results[case.name] = (None, error_text(exc))
            bar.update()
    return results
