"""The language-model options that ``segment`` and ``evaluate`` share (one call each)."""

from __future__ import annotations

import argparse

from .encoding import ENCODINGS
from .prompt import APPROACHES, check_approach


def _approaches(text: str) -> str:
    try:
        return ",".join(check_approach(a.strip()) for a in text.split(",") if a.strip())
    except Exception:
        raise argparse.ArgumentTypeError(
            f"{text!r}: choose from {', '.join(APPROACHES)} (comma-separated where several)") from None


def _int_at_least(minimum: int, what: str):
    """An argparse ``type=`` reading an integer of at least ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be {what}, got {value}")
        return value
    return parse


_positive_int = _int_at_least(1, "a positive integer")
_non_negative_int = _int_at_least(0, "0 or more")


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


def _single_approach(text: str) -> str:
    value = _approaches(text)
    if "," in value:
        raise argparse.ArgumentTypeError(
            f"{text!r}: segment takes one approach ({', '.join(APPROACHES)}); "
            "'pickseg evaluate' compares several")
    return value


def add_llm_args(parser: argparse.ArgumentParser, multiple: bool = False) -> None:
    """Add the ``--method llm`` options; ``multiple`` lets ``--approach`` name several (evaluate)."""
    g = parser.add_argument_group("language model (--method llm)")
    g.add_argument("--llm", default="local", metavar="SPEC",
                   help="backend: 'local' (embedded SmolLM2-135M via llama-cpp-python, offline), "
                        "'local:PATH.gguf' (another GGUF file) or 'openai:MODEL' (any OpenAI-compatible "
                        "server; reads OPENAI_API_KEY and OPENAI_BASE_URL). Default: local")
    g.add_argument("--llm-base-url", default=None, metavar="URL",
                   help="server for openai:MODEL, e.g. http://localhost:11434/v1 (Ollama); "
                        "overrides OPENAI_BASE_URL")
    g.add_argument("--approach", type=_approaches if multiple else _single_approach, default="C", metavar="A|B|C|feedback",
                   help="the paper's teaching: A (Table I explanation), B (example recordings), "
                        "C (both), feedback (C plus stored corrections)"
                        + ("; several, comma-separated, e.g. A,B,C,feedback" if multiple else "")
                        + ". Default: C")
    g.add_argument("--encoding", choices=ENCODINGS, default="summary",
                   help="how the series is written: raw (the paper's normalised 20 Hz table) or "
                        "summary (runs of dominant axes and magnitudes; far fewer tokens). Default: summary")
    g.add_argument("--no-cache", action="store_true",
                   help="always ask the model, even when the call log holds an identical request")
    g.add_argument("--prompt-dir", default=None, metavar="DIR",
                   help="your own copies of the prompt templates (*.md); missing files fall back "
                        "to the packaged ones")
    g.add_argument("--llm-log", default=None, metavar="PATH",
                   help="SQLite call log (default $PICKSEG_HOME/llm-log.sqlite3, PICKSEG_HOME=~/.pickseg)")
    g.add_argument("--feedback-store", default=None, metavar="PATH",
                   help="corrections for --approach feedback (default $PICKSEG_HOME/feedback.sqlite3)")
    g.add_argument("--llm-context", type=_positive_int, default=None, metavar="TOKENS",
                   help="the model's context window, when pickseg does not know it (default 8192 "
                        "for unknown models and for local)")
    g.add_argument("--llm-temperature", type=float, default=0.0, metavar="T",
                   help="sampling temperature of the model (default 0)")
    g.add_argument("--llm-seed", type=int, default=0, metavar="N",
                   help="sampling seed (default 0)")
    g.add_argument("--llm-max-tokens", type=_positive_int, default=400, metavar="N",
                   help="longest answer, in tokens (default 400); a truncated JSON answer keeps its "
                        "complete segments")
    g.add_argument("--llm-timeout", type=_positive_float, default=60.0, metavar="S",
                   help="deadline of one request in seconds: connecting, waiting and reading the "
                        "whole reply (a server that trickles bytes is cut there too; default 60). "
                        "Replies over 2 MB are cut and refused")
    g.add_argument("--llm-retries", type=_non_negative_int, default=4, metavar="N",
                   help="retries on 429, 5xx and refused connections, with exponential back-off "
                        "honouring Retry-After (default 4); a timed-out request is retried once at "
                        "most, so with the defaults a hung server is given up after 2 × 60 s + 1 s")
    g.add_argument("--llm-concurrency", type=_positive_int, default=4, metavar="N",
                   help="requests in flight at once when segmenting many recordings (default 4)")


def approaches_from_args(args: argparse.Namespace) -> list[str]:
    """The approaches ``--approach`` names, in order (``A,B,C,feedback`` → four)."""
    return args.approach.split(",")


def llm_params_from_args(args: argparse.Namespace) -> dict:
    """Keyword arguments of :class:`~pickseg.segmenters.llm.LLMSegmenter` (first approach named)."""
    return dict(
        approach=approaches_from_args(args)[0],
        llm=args.llm, base_url=args.llm_base_url, encoding=args.encoding, no_cache=args.no_cache,
        prompt_dir=args.prompt_dir, log_path=args.llm_log, feedback_path=args.feedback_store,
        context_window=args.llm_context, temperature=args.llm_temperature, seed=args.llm_seed,
        max_tokens=args.llm_max_tokens, timeout=args.llm_timeout, max_retries=args.llm_retries,
        concurrency=args.llm_concurrency,
    )
