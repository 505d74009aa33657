"""pickseg segment: recordings in, segmentations out (docs/formats.md, Output)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from contextlib import contextmanager
from pathlib import Path

from .common import BatchNotes, add_input_args, info, input_options, training_examples, warn
from .common import error as print_error
from .methods import add_method_args, methods_help, params_from_args

EPILOG = """\
examples:
  pickseg segment demo.mat                          # default method, paper's text form
  pickseg segment demo.mat --format json
  pickseg segment runs/*.mat --out seg/ --jobs 2    # batch: one JSON per recording, resumable
  pickseg segment demo.mat --method guided --instruction "twist it and then pull it"
  pickseg segment demo.mat --method examples --examples my_dataset/
  pickseg segment demo.mat --method llm --approach C --llm local
  pickseg segment base_frame.mat --frame initial    # poses logged in the robot base frame

"""


def add_parser(sub, name, help_text):
    p = sub.add_parser(name, help=help_text, description=(
        "Segment each recording into primitive actions (pull, slide, swing, tilt, twist). Prints "
        "the paper's form 'twist (Index 0–62), pull (Index 63–170)' or the JSON object of docs/formats.md (Output); "
        "with --out, writes DIR/NAME.json per recording (atomically; existing outputs are kept "
        "unless --force, so an interrupted batch resumes)."),
        epilog=EPILOG + methods_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recordings", nargs="+", metavar="RECORDING",
                   help=".mat/.csv/.npz recordings, ROS bags (.bag, .db3, .mcap, a ROS 2 bag folder), UR RTDE logs "
                        "or velocity tables (a folder means every recording in it)")
    from ..segmenters import DEFAULT_METHOD, METHODS

    p.add_argument("--method", default=None, choices=METHODS,
                   help=f"{', '.join(METHODS)} (default {DEFAULT_METHOD})")
    p.add_argument("--examples", metavar="DIR", help="labelled recordings to learn from (a dataset's train/ "
                   "and test/, or a folder of NAME.mat + NAME.labels.json)")
    p.add_argument("--model", metavar="FILE", help="an examples model written by 'pickseg fit' (instead of --examples)")
    p.add_argument("--use-feedback", nargs="?", const="", default=None, metavar="STORE",
                   help="also learn from the corrections in a feedback store (default store when no path)")
    p.add_argument("--parse-with-llm", action="store_true",
                   help="guided method: let the --llm model read the sentence (the built-in parser is the fallback)")
    p.add_argument("--format", choices=["text", "json"], default="text", help="output form (default text)")
    p.add_argument("--explain", action="store_true",
                   help="show the evidence behind each segment: how much of the motion is rotation, the "
                        "axis shares, peak speeds, Table I's vote and why the label fits (or does not); "
                        "with --format json, an 'evidence' list")
    p.add_argument("-o", "--out", metavar="DIR", help="write DIR/NAME.json per recording instead of printing")
    p.add_argument("-r", "--recursive", action="store_true",
                   help="a folder means every recording in it and in all its subfolders")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="recordings segmented in parallel (default 1)")
    p.add_argument("--force", action="store_true", help="recompute outputs that already exist in --out")
    add_method_args(p, "segment")
    add_input_args(p)
    return p


def build_segmenter(args: argparse.Namespace, fit: bool = True):
    """The fitted segmenter the options of ``pickseg segment`` describe (unfitted: ``fit=False``).

    The feedback store is read here, not in ``fit``: its corrections join the examples of the
    learned methods (``--use-feedback``) or the llm's prompt (``--approach feedback``).
    """
    from ..errors import PicksegError
    from ..segmenters import DEFAULT_METHOD, get_segmenter

    method = args.method or DEFAULT_METHOD
    params = params_from_args(method, args)
    if method == "guided" and args.parse_with_llm:
        params["llm"] = args.llm
    if method == "llm" and params.get("approach") == "feedback":
        from ..feedback import FeedbackStore

        params["corrections"] = FeedbackStore(args.feedback_store).list()
    if args.model:
        if method not in ("examples", "guided"):
            raise PicksegError(args.model, f"--model holds an examples model; it does not apply to --method {method}")
        from ..segmenters.examples import ExamplesSegmenter

        base = ExamplesSegmenter.load(args.model)
        if method == "examples":
            return base
        guided = get_segmenter("guided", **params, base=base)
        return guided.fit() if fit else guided
    try:
        seg = get_segmenter(method, **params)
    except ValueError as exc:
        raise PicksegError(None, str(exc)) from None
    if not fit:
        return seg
    from ..segmenters.builtin_cache import fit_segmenter

    examples = training_examples(args, learns=method in ("examples", "guided"))
    fit_segmenter(seg, examples)  # none: the built-in model, from the cache
    from ..segmenters.base import vocabulary_message

    message = vocabulary_message(method, seg.vocabulary_, (lab for ex in examples for lab in ex.truth.labels),
                                 f"the labels of {args.examples}")
    if message:
        warn(message)
    return seg


def _expand(paths: list[str], recursive: bool = False) -> list[Path]:
    """Files as given; a folder means its recordings (a dataset's ``test/`` when it has one), or
    with ``recursive`` every recording under it. A folder with none directly in it but some in
    its subfolders is refused with the hint to pass -r (rather than "no recordings")."""
    from ..errors import PicksegError
    from ..io import find_recordings
    from ..io.dataset import is_recording_path, natural_key
    from ..io.rosbag import is_bag

    out: list[Path] = []
    for p in map(Path, paths):
        if not p.is_dir() or is_bag(p):  # a ROS 2 bag folder is one recording
            out.append(p)
            continue
        if recursive:
            found = [q for q in _walk(p) if is_recording_path(q)]
            out += sorted(found, key=lambda q: [natural_key(Path(part)) for part in q.relative_to(p).parts])
            continue
        found = find_recordings(p / "test") if (p / "test").is_dir() else find_recordings(p)
        if not found:
            deeper = sum(1 for q in _walk(p) if is_recording_path(q))
            if deeper:
                raise PicksegError(p, f"no recordings directly in it, {deeper} in its subfolders: "
                                      "pass -r to segment those")
        out += found
    return out


def _walk(root: Path):
    """Every path under ``root`` (hidden folders and bag folders' insides skipped), no symlink loops."""
    import os

    from ..io.rosbag import is_bag

    for dirpath, dirnames, filenames in os.walk(root):
        here = Path(dirpath)
        keep = []
        for d in sorted(dirnames):
            if d.startswith("."):
                continue
            if is_bag(here / d):
                yield here / d  # one recording: do not descend into it
            else:
                keep.append(d)
        dirnames[:] = keep
        for f in filenames:
            yield here / f


def _check_unique_outputs(paths: list[Path]) -> None:
    """Two inputs with one stem would write one DIR/NAME.json: refuse before anything is lost."""
    from ..errors import PicksegError

    seen: dict[str, Path] = {}
    for p in paths:
        if p.stem in seen and seen[p.stem].resolve() != p.resolve():
            raise PicksegError(p, f"would write the same {p.stem}.json as {seen[p.stem]}; "
                                  "segment them into different --out folders")
        seen.setdefault(p.stem, p)


# worker state for --jobs (set once per process by the pool initialiser)
_WORKER: dict = {}


def _init_worker(segmenter, args, provenance: dict | None = None) -> None:
    _WORKER.update(seg=segmenter, options=input_options(args), explain=args.explain, prov=provenance)


def _segment_one(path: Path) -> tuple[Path, dict | None, str | None, list[str]]:
    """Segment one file; errors come back as text so one bad file cannot stop a batch."""
    from ..errors import PicksegError
    from ..io import load_motion

    try:
        motion = load_motion(path, _WORKER["options"])
        result = _WORKER["seg"].predict(motion)
        result.recording = path.name
        doc = result.to_dict()
        if _WORKER["explain"]:
            from ..explain import explain

            doc["evidence"] = [e.to_dict() for e in explain(motion, result)]
        advice = list(motion.advice) if getattr(_WORKER["seg"], "reads_fruit_frame", True) else []
        notes = (["repaired " + "; ".join(motion.repairs)] if motion.repairs else []) + advice + list(result.notes)
        if _WORKER.get("prov") is not None:
            from ..provenance import for_recording

            doc["provenance"] = for_recording(_WORKER["prov"], path, motion.repairs)
        return path, doc, None, notes
    except PicksegError as exc:
        return path, None, str(exc) if exc.path else f"{path}: {exc}", []
    except Exception as exc:  # one file must not end a batch with a traceback
        return path, None, f"{path}: unexpected failure ({type(exc).__name__}: {exc})", []


def run(args: argparse.Namespace) -> int:
    from ..errors import PicksegError
    from ..io import check_out_dir, ensure_dir

    paths = _expand(args.recordings, getattr(args, "recursive", False))
    if not paths:
        raise PicksegError(args.recordings[0], "no recordings found")
    if args.jobs < 1:
        raise PicksegError(None, "--jobs must be at least 1")
    out_dir = Path(args.out) if args.out else None
    if out_dir is not None:
        _check_unique_outputs(paths)
        check_out_dir(out_dir, "out")  # a file in the way fails now; the folder is made with the first answer
        if out_dir.is_dir():
            _remove_stale_temporaries(out_dir)
    prov = run_provenance_of(args, build_segmenter(args, fit=False))
    todo, skipped, seen = [], 0, {}
    for p in paths:
        if out_dir is not None:
            target = out_dir / f"{p.stem}.json"
            seen[p] = _signature(target)
            if not args.force and output_is_done(target, p, prov):
                skipped += 1
                continue
        todo.append(p)
    segmenter = build_segmenter(args) if todo else None
    batch_notes = BatchNotes(len(paths) > 1)
    failures: list[str] = []
    written = 0
    for path, doc, error, notes in _map(segmenter, args, todo, prov):
        if error:
            failures.append(error)
            print_error(error)
            continue
        for note in cap_notes(batch_notes.keep(path, notes)):
            warn(f"{path}: {note}")
        if out_dir is not None:
            try:  # one output that cannot be written (a folder in its place) must not end the batch
                ensure_dir(out_dir, "out")
                outcome = _commit(out_dir / f"{path.stem}.json", doc, seen[path], path, prov)
            except PicksegError as exc:
                outcome = str(exc)
            if outcome == "written":
                written += 1
            elif outcome == "done":
                skipped += 1
            else:
                failures.append(outcome)
                print_error(outcome)
        elif args.format == "json":
            print(json.dumps(doc))
        else:
            from ..types import Segmentation

            seg = Segmentation.from_dict(doc)
            print(f"{path.name}: {seg.to_text()}" if len(paths) > 1 else seg.to_text())
            if "evidence" in doc:
                from ..explain import explain_lines

                print("\n".join(explain_lines(doc["evidence"], seg.rate_hz)))
    for line in batch_notes.summary():
        warn(line)
    if out_dir is not None or len(paths) > 1:
        info(f"{len(paths)} recording(s): {written if out_dir else len(todo) - len(failures)} segmented, "
             f"{skipped} already done, {len(failures)} failed")
    return 2 if failures else 0


def cap_notes(notes: list[str], limit: int = 20) -> list[str]:
    """At most ``limit`` warning lines per recording, then "… and N more"."""
    from ..segmenters.llm.repair import cap_lines

    return cap_lines(notes, limit)


# -- provenance and resume ---------------------------------------------------------------------
def run_provenance_of(args: argparse.Namespace, segmenter) -> dict:
    """The provenance every output of this run shares: method, parameters, input, training data."""
    from ..provenance import run_provenance
    from ..segmenters import DEFAULT_METHOD

    method = args.method or DEFAULT_METHOD
    opts = input_options(args)
    return run_provenance(method, segmenter.get_params(), input=opts.input, rate_hz=opts.rate_hz,
                          sigma_s=opts.sigma_s, frame=opts.frame,
                          learned_from=learned_from(args, method, segmenter))


def learned_from(args: argparse.Namespace, method: str, segmenter) -> dict | None:
    """What the method learns from: a model file, an examples folder, the built-in
    demonstrations (each with a content hash), or nothing; plus a feedback store it reads."""
    from .. import __version__
    from ..provenance import sha256_file, sha256_files

    params = segmenter.get_params()
    if args.model:
        out: dict | None = {"kind": "model", "path": str(args.model), "sha256": sha256_file(args.model)}
    elif method == "rules" or (method == "llm" and str(params.get("approach", "")).upper() == "A"):
        out = None
    elif args.examples:
        out = {"kind": "examples", "path": str(args.examples),
               "sha256": sha256_files(_example_files(Path(args.examples)), args.examples)}
    else:
        out = {"kind": "built-in demonstrations", "pickseg": __version__}
    store = _feedback_store(args, method)
    if store and Path(store).is_file():
        out = {**(out or {}), "feedback": {"path": str(store), "sha256": sha256_file(store)}}
    return out


def _feedback_store(args: argparse.Namespace, method: str) -> str | None:
    """The feedback store this run reads: --use-feedback's for the learned methods, --feedback-store
    for the llm (the default store when the option names none)."""
    if method in ("examples", "guided") and getattr(args, "use_feedback", None) is not None:
        from ..feedback.store import default_store_path

        return args.use_feedback or str(default_store_path())
    if method == "llm":
        return getattr(args, "feedback_store", None)
    return None


def _example_files(root: Path) -> list[Path]:
    """The recordings and sidecars an examples folder (or file) holds: what training reads."""
    from ..io import find_recordings, labels_path

    if not root.is_dir():
        recs = [root]
    else:
        recs = [p for sub in ("train", "test") if (root / sub).is_dir() for p in find_recordings(root / sub)]
        recs = recs or find_recordings(root)
    return [f for r in recs for f in (r, labels_path(r)) if f.is_file()]


def output_is_done(target: Path, recording: Path, prov: dict) -> bool:
    """An existing output counts only if it is a valid segmentation of this recording's bytes,
    made by the same method, parameters, preprocessing and training data."""
    from ..errors import PicksegError
    from ..jsonsafe import load_file
    from ..provenance import for_recording, same_run
    from ..types import Segmentation

    if not target.is_file():
        return False
    try:
        doc = load_file(target, "segmentation JSON")
        Segmentation.from_dict(doc)  # contiguous, covering its n_samples, known labels
    except (PicksegError, ValueError, KeyError, TypeError, AttributeError):
        return False
    if doc.get("recording") != recording.name:
        return False
    return same_run(doc.get("provenance"), for_recording(prov, recording))


def _signature(path: Path) -> tuple | None:
    """What a file is now (inode, mtime, size): a rename by another run changes it."""
    try:
        st = path.stat()
    except OSError:
        return None
    return (st.st_ino, st.st_mtime_ns, st.st_size)


def _commit(target: Path, doc: dict, seen: tuple | None, recording: Path, prov: dict) -> str:
    """Write ``target`` unless another run wrote it since this one looked (compare-and-rename).

    Under a lock on the folder: unchanged since the scan → written; rewritten meanwhile with
    this run's answer → "done"; rewritten meanwhile with another valid answer → kept, and the
    returned line says so (nobody's fresh answer is overwritten).
    """
    from ..io import atomic_write_text
    from ..jsonsafe import load_file
    from ..types import Segmentation

    with folder_lock(target.parent):
        if _signature(target) != seen:
            if output_is_done(target, recording, prov):
                return "done"
            try:
                other = load_file(target, "segmentation JSON")
                Segmentation.from_dict(other)
            except Exception:  # noqa: BLE001 - not a valid answer: nothing to keep
                pass
            else:
                return (f"{target}: written meanwhile by another run (method "
                        f"{other.get('method') or '?'}); kept it, this run's answer is not saved "
                        "(give concurrent batches different --out folders)")
        atomic_write_text(target, json.dumps(doc, indent=1) + "\n")
    return "written"


@contextmanager
def folder_lock(folder: Path):
    """An exclusive advisory lock on ``folder`` itself (no lock file is left behind)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: renames are still atomic
        yield
        return
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing releases the lock


def _remove_stale_temporaries(out_dir: Path, older_than_s: float = 60.0) -> None:
    """Temporary files a killed run left behind (``.NAME.json.*.tmp``); a running one's are young."""
    import time

    cutoff = time.time() - older_than_s
    for tmp in out_dir.glob(".*.json.*.tmp"):
        try:
            if tmp.stat().st_mtime < cutoff:
                tmp.unlink()
        except OSError:
            pass


def _map(segmenter, args, paths: list[Path], prov: dict | None = None):
    """Results in input order, serially or over a process pool, with a progress bar for batches."""
    if not paths:
        return
    from tqdm import tqdm

    from .common import show_progress

    bar = tqdm(total=len(paths), unit="rec", desc="segment", file=sys.stderr,
               disable=not show_progress(args, len(paths)))
    threads = int(getattr(segmenter, "concurrency", 1) or 1)  # an LLM waits on its server, not the CPU
    if threads > 1 and len(paths) > 1:  # --jobs does not apply: requests overlap in threads
        from concurrent.futures import ThreadPoolExecutor

        _init_worker(segmenter, args, prov)
        with ThreadPoolExecutor(max_workers=min(threads, len(paths))) as pool:
            for res in pool.map(_segment_one, paths):
                yield res
                bar.update()
    elif args.jobs == 1 or len(paths) == 1:
        _init_worker(segmenter, args, prov)
        for p in paths:
            yield _segment_one(p)
            bar.update()
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=args.jobs, initializer=_init_worker, initargs=(segmenter, args, prov)) as pool:
            for res in pool.map(_segment_one, paths):
                yield res
                bar.update()
    bar.close()
