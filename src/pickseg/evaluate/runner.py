"""Run methods over a dataset's test recordings, score them, and write the results.

Per method: fit once on the ``train/`` examples, predict each test recording (cached, so a
re-run resumes where it stopped), score each prediction against its sidecar. A dataset with no
``train/`` whose recordings are labelled is evaluated by leave-one-recording-out
cross-validation instead for the methods that learn (each recording predicted by the method
fitted on the others): fitting the built-in Table I examples would score a user's own
vocabulary at zero. The LLM feedback
approach instead runs :func:`pickseg.segmenters.llm.protocol.feedback_protocol`, which
corrects the model on validation recordings and predicts the rest, so it is scored over fewer
recordings (43 segments in the paper). A recording that fails is reported and skipped; the
others are still scored.
"""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path
from typing import Callable, Sequence

from ..errors import PicksegError
from ..io import load_examples
from ..segmenters.base import Segmenter
from ..segmenters.builtin_cache import fit_segmenter
from ..types import Example

LEAVE_ONE_OUT = "leave-one-out"
from .cache import PredictionCache, public_params
from .data import Case, InputOptions, load_case, training_digest
from .methods import MethodSpec
from .predict import checked, error_text, predict_cases, predict_one, progress_bar, usage_of
from .result import EvaluationResult, Failure, MethodRun

# The paper's starred sequences (Table II): the five the feedback approach learns from.
PAPER_VALIDATION: tuple[int, ...] = (1, 5, 10, 14, 16)


def _validation_matcher():
    """The feedback protocol's name matching (one definition for both), imported when needed:
    only feedback runs use it, and the LLM package is optional for evaluation."""
    try:
        from ..segmenters.llm.protocol import in_validation, recording_stem
    except ImportError as exc:
        raise PicksegError(None, f"the feedback approach is unavailable ({exc})") from None
    return in_validation, recording_stem


def resolve_validation(cases: Sequence[Case], validation: Sequence[str | int] | None) -> list[str]:
    """Validation names from names/stems or 1-based sequence numbers (default: the paper's)."""
    _, recording_stem = _validation_matcher()
    names = [c.name for c in cases]
    if validation is None:  # the paper's starred sequences: by name (seq_01 …), else by position
        picked = [f"seq_{i:02d}" for i in PAPER_VALIDATION if f"seq_{i:02d}" in names]
        picked = picked or [names[i - 1] for i in PAPER_VALIDATION if i <= len(names)]
        return picked if len(picked) < len(names) else picked[:-1]  # leave one to score
    out = []
    for v in validation:
        s = str(v).strip()
        if s.isdigit() and s not in names:
            i = int(s)
            if not 1 <= i <= len(names):
                raise PicksegError(None, f"validation sequence {i} is out of range 1..{len(names)}")
            out.append(names[i - 1])
        elif recording_stem(s) in names:
            out.append(recording_stem(s))
        else:
            raise PicksegError(None, f"validation recording {s!r} is not among the test recordings")
    return list(dict.fromkeys(out))


def _make(spec: MethodSpec) -> Callable[..., Segmenter]:
    """A factory for the spec's segmenter, tried once so a bad name or parameter fails early."""
    from ..segmenters import get_segmenter

    try:
        get_segmenter(spec.name, **spec.params)
    except (ValueError, TypeError) as exc:
        raise PicksegError(None, f"method {spec.label}: {exc}") from None
    return partial(get_segmenter, spec.name, **spec.params)


def run_method(
    spec: MethodSpec, train: list[Example], cases: list[Case], out_dir: Path, options: InputOptions,
    jobs: int = 1, force: bool = False, progress: bool = True, validation: Sequence[str] = (),
    train_digest: str = "", cross_validate: bool = False,
) -> tuple[MethodRun, list[Failure]]:
    """Predict every case with one method, reusing cached predictions unless ``force``.

    The cache key holds the method, its parameters, the preprocessing and ``train_digest``, so
    new training data or settings recompute rather than reuse. ``cross_validate``: each case is
    predicted by the method fitted on the other cases (``train`` is not used; ``train_digest``
    should then digest the cases).
    """
    from ..provenance import run_provenance

    cross_validate = cross_validate and spec.learns and not spec.is_feedback
    kind = "the other test recordings (leave-one-out)" if cross_validate else "train/ recordings"
    learned = None if spec.name == "rules" else {"kind": kind, "content_sha1": train_digest}
    prov = run_provenance(spec.name, spec.params, input=options.input, rate_hz=options.rate_hz,
                          sigma_s=options.sigma_s, frame=options.frame, learned_from=learned)
    cache = PredictionCache(out_dir / "predictions" / spec.label, {
        "method": spec.name, "params": public_params(spec.params), "input": options.to_dict(),
        "train": train_digest, "validation": list(validation) if spec.is_feedback else None,
        **({"protocol": LEAVE_ONE_OUT} if cross_validate else {})}, prov)
    run, failures = MethodRun(spec), []
    if spec.is_feedback:
        in_validation, _ = _validation_matcher()
        targets = [c for c in cases if not in_validation(c.name, validation)]
    else:
        targets = list(cases)
    todo = []
    for case in targets:
        hit = None if force else cache.get(case.name, len(case.motion), case.digest)
        if hit is None:
            todo.append(case)
        else:
            run.predictions[case.name], run.info[case.name] = hit
    if todo and spec.is_feedback:
        todo = targets  # the protocol runs over the whole test set at once
    if not todo:
        return run, failures

    if spec.is_feedback:
        results = _run_feedback(spec, train, cases, validation)
    elif cross_validate:
        with progress_bar(len(todo), f"{spec.label} (leave-one-out)", progress) as bar:
            results, run.vocabulary = _run_leave_one_out(spec, cases, todo, bar)
    else:
        with progress_bar(len(todo), spec.label, progress) as bar:
            try:
                seg = fit_segmenter(_make(spec)(), train)
            except PicksegError:
                raise
            except Exception as exc:  # noqa: BLE001 - a method that cannot fit fails its cases
                results = {c.name: (None, f"fit failed: {error_text(exc)}") for c in todo}
            else:
                run.vocabulary = tuple(seg.vocabulary_)
                results = predict_cases(seg, todo, jobs, bar)

    for case in todo:
        pred, info = results.get(case.name, (None, "no prediction returned"))
        if pred is None:
            failures.append(Failure(spec.label, case.name, info))
            continue
        pred.method, pred.recording = spec.label, case.path.name
        if run.vocabulary is not None:  # kept with the prediction, for a later run from the cache
            info = {**info, "vocabulary": list(run.vocabulary)}
        cache.put(case.name, pred, info, case.digest, case.path, case.motion.repairs)
        run.predictions[case.name], run.info[case.name] = pred, info
        run.computed += 1
    return run, failures


def _run_leave_one_out(spec: MethodSpec, cases: list[Case], todo: list[Case], bar
                       ) -> tuple[dict[str, tuple], tuple[str, ...] | None]:
    """Each case in ``todo`` predicted by the method fitted on every other case (one fit per
    fold), and the labels the folds' fits can name together."""
    build = _make(spec)
    results: dict[str, tuple] = {}
    vocabulary: dict[str, None] = {}
    for case in todo:
        train = [Example(c.motion, c.truth) for c in cases if c.name != case.name]
        try:
            seg = fit_segmenter(build(), train)
            vocabulary.update(dict.fromkeys(seg.vocabulary_))
            pred, info = predict_one(seg, case)
            results[case.name] = (pred, {**info, "protocol": LEAVE_ONE_OUT})
        except PicksegError as exc:
            results[case.name] = (None, f"fold without it: {exc.message}")
        except Exception as exc:  # noqa: BLE001 - one fold that fails must not stop the others
            results[case.name] = (None, f"fold without it: {error_text(exc)}")
        bar.update()
    return results, (tuple(vocabulary) if vocabulary else None)


def _run_feedback(spec: MethodSpec, train: list[Example], cases: list[Case],
                  validation: Sequence[str]) -> dict[str, tuple]:
    """The paper's feedback protocol: corrections on ``validation``, predictions for the rest."""
    try:
        from ..segmenters.llm.protocol import feedback_protocol
    except ImportError as exc:
        raise PicksegError(None, f"the feedback approach is unavailable ({exc})") from None
    in_validation, recording_stem = _validation_matcher()
    build, made = _make(spec), []

    def make(**kw):  # the protocol passes approach= and corrections=; keep each for its usage
        made.append(build(**kw))
        return made[-1]

    tests = [(c.name, c.motion, c.truth) for c in cases]
    t0 = time.perf_counter()
    try:
        preds = dict(feedback_protocol(make, train, tests, validation=tuple(validation)))
    except PicksegError:
        raise
    except Exception as exc:  # noqa: BLE001 - report against every recording it should predict
        return {c.name: (None, f"feedback protocol failed: {error_text(exc)}")
                for c in cases if not in_validation(c.name, validation)}
    n = max(1, len(preds))
    info: dict = {"elapsed_s": round((time.perf_counter() - t0) / n, 4), "protocol": "feedback",
                  "validation": list(validation)}
    usage: dict[str, float] = {}
    for seg in made:  # corrections on validation included: the protocol's whole cost
        for k, v in (usage_of(seg) or {}).items():
            usage[k] = usage.get(k, 0) + v
    if usage:
        info["usage"] = {k: v / n for k, v in usage.items()}
    by_stem = {c.name: c for c in cases}
    results = {}
    for name, pred in preds.items():
        stem = recording_stem(name)
        case = by_stem.get(stem)
        if case is None:
            continue
        try:
            results[stem] = (checked(pred, case), dict(info))
        except (TypeError, ValueError) as exc:
            results[stem] = (None, error_text(exc))
    return results


def load_test_set(dataset_dir: Path, options: InputOptions, within: Path | None = None
                  ) -> tuple[list[Example], list[Case], list[Failure]]:
    """The dataset's training examples and labelled test cases. A test recording that cannot be
    loaded (or, with ``within``, leads out of that folder) is a failure, not an error, unless
    none can be loaded (then nothing could be scored)."""
    from .. import io

    ds = io.load_dataset(dataset_dir)
    outside: list[Failure] = []
    if within is not None:
        ds.train, ds.test, outside = _confine(ds, Path(within))
    if not ds.test:
        raise PicksegError(dataset_dir, "no test recordings to evaluate")
    train = load_examples(list(ds.train), options)
    cases, failures = [], list(outside)
    for path in ds.test:
        try:
            cases.append(load_case(Path(path), options))
        except PicksegError as exc:
            failures.append(Failure("*", Path(path).stem, exc.message))
    stems = [c.name for c in cases]
    if len(set(stems)) < len(stems):
        dup = next(n for n in stems if stems.count(n) > 1)
        raise PicksegError(dataset_dir, f"two test recordings are both named {dup!r} (predictions "
                                        "and plots are keyed by name): rename one")
    if not cases:
        first = failures[0]
        more = f" (and {len(failures) - 1} more)" if len(failures) > 1 else ""
        raise PicksegError(dataset_dir, f"none of its {len(failures)} test recordings can be scored; "
                                        f"{first.recording}: {first.error}{more}. evaluate needs "
                                        "NAME.labels.json sidecars; 'pickseg segment' needs none")
    return train, cases, failures


def evaluate_dataset(
    dataset_dir: str | Path,
    methods: list[MethodSpec],
    out_dir: str | Path | None = None,
    jobs: int = 1,
    force: bool = False,
    progress: bool = True,
    plots: bool = True,
    validation: Sequence[str | int] | None = None,
    options: InputOptions | None = None,
    within: str | Path | None = None,
    examples: str | Path | None = None,
) -> EvaluationResult:
    """Evaluate ``methods`` on ``dataset_dir``; writes metrics.json, report.md and plots.

    Load (:func:`load_test_set`), run each method (:func:`run_method`), score its predictions
    (:func:`~.scoring.score_run`), write (:func:`~.report.write_outputs`). ``out_dir`` defaults
    to ``DATASET/eval``. ``within``: a folder no recording or sidecar may lead out of (the page
    passes its DIR; a symlink out is reported, not read). ``examples``: labelled recordings the
    learned methods fit on instead of ``train/`` (no cross-validation then). Check
    :attr:`EvaluationResult.failures`: the command line exits non-zero when any recording failed.
    """
    from .. import io
    from .report import write_outputs
    from .scoring import score_run

    dataset_dir = Path(dataset_dir)
    if not methods:
        raise PicksegError(None, "no methods to evaluate")
    out_dir = Path(out_dir) if out_dir is not None else dataset_dir / "eval"
    io.ensure_dir(out_dir, "out_dir")  # before any work: a file in the way fails now, in one line
    options = options or InputOptions()
    train, cases, failures = load_test_set(dataset_dir, options, within)
    if examples is not None:
        train = load_examples(examples, options)
    cross_validate = (not train and examples is None and len(cases) >= 2 and not (dataset_dir / "train").is_dir()
                      and any(m.learns and not m.is_feedback for m in methods))
    train_digest = training_digest([Example(c.motion, c.truth) for c in cases] if cross_validate else train)
    valid = resolve_validation(cases, validation) if any(m.is_feedback for m in methods) else []

    runs, scores, summaries = {}, {}, {}
    for spec in methods:
        run, fails = run_method(spec, train, cases, out_dir, options, jobs, force, progress, valid,
                                 train_digest, cross_validate)
        runs[spec.label] = run
        scores[spec.label], summaries[spec.label], unscored = score_run(run, cases)
        failures += fails + unscored
    result = EvaluationResult(dataset_dir, out_dir, methods, cases, runs, scores, summaries,
                              failures, valid, options, notes=_vocabulary_notes(methods, runs, cases),
                              protocol=LEAVE_ONE_OUT if cross_validate else "train",
                              examples=Path(examples) if examples is not None else None)
    write_outputs(result, plots=plots)
    return result


def _vocabulary_notes(methods: list[MethodSpec], runs: dict[str, MethodRun], cases: list[Case]) -> list[str]:
    """A line per method that cannot name some of the test recordings' labels (e.g. rules, which
    stays Table I, on a user's own primitives). A method answered from the cache has its
    vocabulary kept with its predictions."""
    from ..segmenters.base import vocabulary_message

    truth = {lab for c in cases for lab in c.truth.labels}
    notes = []
    for spec in methods:
        run = runs[spec.label]
        vocabulary = run.vocabulary
        if vocabulary is None:
            kept = [i["vocabulary"] for i in run.info.values() if isinstance(i, dict) and i.get("vocabulary")]
            if not kept:
                continue  # nothing tells what it can name (a feedback run, an old cache)
            vocabulary = kept[0]
        message = vocabulary_message(spec.label, vocabulary, truth, "labels of the test recordings")
        if message:
            notes.append(message)
    return notes


def _confine(ds, root: Path) -> tuple[list[Path], list[Path], list[Failure]]:
    """The dataset's recordings whose file and sidecar stay inside ``root``, and the others as failures."""
    from ..io import labels_path

    root = root.resolve()
    keep: dict[str, list[Path]] = {"train": [], "test": []}
    out = []
    for part in keep:
        for path in getattr(ds, part):
            side = labels_path(path)
            if not Path(path).resolve().is_relative_to(root) or (
                    (side.exists() or side.is_symlink()) and not side.resolve().is_relative_to(root)):
                out.append(Failure("*", Path(path).stem, "the recording or its sidecar leads outside "
                                   "the served directory (a symlink?); not read"))
            else:
                keep[part].append(path)
    return keep["train"], keep["test"], out
