"""The paper's GPT segmenter, on any backend: ``LLMSegmenter(approach=...).fit(train).predict(m)``.

One prediction = fit the prompt to the context window, ask (or answer from the call log),
parse, repair what is unambiguous, ask once more with the validation error if needed, and
return a contiguous :class:`~pickseg.types.Segmentation` whose notes say what was dropped
from the prompt and what was repaired in the answer.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from ...errors import PicksegError
from ...types import Example, Motion, Segmentation
from ..base import Segmenter
from ..params import BASE_URL, Param, flag_bool, non_negative_int, positive_int, positive_seconds
from .backends import Backend, Completion, make_backend
from .log import CallLog, request_hash
from .parse import ReplyError, parse_reply, segmentation_schema
from .encoding import ENCODINGS
from .prompt import APPROACHES, Prompt, PromptBuilder, check_approach, prompt_vocabulary
from .repair import repair
from .templates import Templates

LOCAL_MAX_SEGMENTS = 8  # a grammar bound so a small model cannot list segments forever (paper: ≤ 5)


@dataclass
class LLMResult:
    """A prediction with its provenance: the final answer text and the logged call ids."""

    segmentation: Segmentation
    answer: str
    call_ids: list[int]
    prompt: Prompt
    repairs: list[str]


class LLMSegmenter(Segmenter):
    """Approach A, B, C or feedback of the paper on a language model (``--method llm``).

    The feedback approach shows ``corrections`` (:class:`~pickseg.feedback.Correction`), which
    the caller reads from a feedback store; the segmenter itself opens only its call log. The
    backend and the prompt are built on first use and are not pickled: a copy sent to another
    process builds its own.
    """

    name = "llm"
    PARAMS = (
        Param("approach", check_approach, "the paper's teaching: A (Table I explanation), B (example "
              "recordings), C (both), feedback (C plus stored corrections)", choices=APPROACHES,
              flag="--approach", metavar="A|B|C|feedback", page=True, several=True),
        Param("llm", str, "backend: 'local' (embedded SmolLM2-135M via llama-cpp-python, offline), "
              "'local:PATH.gguf' (another GGUF file) or 'openai:MODEL' (any OpenAI-compatible server; "
              "reads OPENAI_API_KEY and OPENAI_BASE_URL)", flag="--llm", metavar="SPEC", page=True),
        BASE_URL,
        Param("encoding", str, "how the series is written: raw (the paper's normalised 20 Hz table) or "
              "summary (runs of dominant axes and magnitudes; far fewer tokens)", choices=ENCODINGS,
              flag="--encoding", page=True),
        Param("no_cache", flag_bool, "always ask the model, even when the call log holds an identical "
              "request", flag="--no-cache"),
        Param("log_path", str, "SQLite call log (default $PICKSEG_HOME/llm-log.sqlite3, "
              "PICKSEG_HOME=~/.pickseg)", flag="--llm-log", metavar="PATH"),
        Param("corrections", None, "corrections the feedback approach shows (from a feedback store)"),
        Param("prompt_dir", str, "your own copies of the prompt templates (*.md); missing files fall "
              "back to the packaged ones", flag="--prompt-dir", metavar="DIR"),
        Param("temperature", float, "sampling temperature of the model", flag="--llm-temperature", metavar="T"),
        Param("seed", int, "sampling seed", flag="--llm-seed", metavar="N"),
        Param("max_tokens", positive_int, "longest answer, in tokens; a truncated JSON answer keeps its "
              "complete segments", flag="--llm-max-tokens", metavar="N"),
        Param("timeout", positive_seconds, "deadline of one request in seconds: connecting, waiting and "
              "reading the whole reply (a server that trickles bytes is cut there too). Replies over 2 MB "
              "are cut and refused", flag="--llm-timeout", metavar="S"),
        Param("max_retries", non_negative_int, "retries on 429, 5xx and refused connections, with "
              "exponential back-off honouring Retry-After; a timed-out request is retried once at most, "
              "so with the defaults a hung server is given up after 2 × 60 s + 1 s",
              flag="--llm-retries", metavar="N"),
        Param("concurrency", positive_int, "requests in flight at once when segmenting many recordings",
              flag="--llm-concurrency", metavar="N"),
        Param("context_window", positive_int, "the model's context window, when pickseg does not know it "
              "(8192 for unknown models and for local)", flag="--llm-context", metavar="TOKENS"),
        Param("per_label", int, "example recordings shown per primitive (approaches B, C, feedback)"),
    )

    def __init__(
        self, approach: str = "C", llm: str = "local", base_url: str | None = None,
        encoding: str = "summary", no_cache: bool = False, log_path: str | Path | None = None,
        corrections: Sequence | None = None,
        prompt_dir: str | Path | None = None, temperature: float = 0.0, seed: int = 0,
        max_tokens: int = 400, timeout: float = 60.0, max_retries: int = 4, concurrency: int = 4,
        context_window: int | None = None, per_label: int = 5,
    ) -> None:
        self.approach = approach
        self.llm = llm
        self.base_url = base_url
        self.encoding = encoding
        self.no_cache = no_cache
        self.log_path = log_path
        self.corrections = corrections
        self.prompt_dir = prompt_dir
        self.temperature = temperature
        self.seed = seed
        self.max_tokens = max_tokens
        self.timeout = timeout
        self.max_retries = max_retries
        self.concurrency = concurrency
        self.context_window = context_window
        self.per_label = per_label
        self._backend: Backend | None = None
        self._builder: PromptBuilder | None = None
        self._lock = threading.Lock()
        self.examples_: list[Example] = []
        self.usage_ = {"calls": 0, "cached": 0, "prompt_tokens": 0, "completion_tokens": 0,
                       "reasks": 0}

    def __getstate__(self) -> dict:
        """Parameters and what was learned; not the lock, the backend or the built prompt."""
        state = dict(self.__dict__)
        del state["_lock"]
        state.update(_backend=None, _builder=None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()

    # -- estimator API ----------------------------------------------------------------------
    def fit(self, examples: Sequence[Example] = ()) -> "LLMSegmenter":
        """Keep the labelled examples (the 25 train recordings) for approaches B, C, feedback.

        With none given, those approaches show pickseg's built-in demonstrations, as the
        examples method learns from them.
        """
        examples = list(examples)
        if not examples and check_approach(self.approach) != "A":
            from ..default_examples import default_examples

            examples = default_examples()
        self.examples_ = examples
        self.vocabulary_ = prompt_vocabulary(self.approach, examples)
        self._builder = None
        return self

    def predict(self, motion: Motion) -> Segmentation:
        return self.predict_detailed(motion).segmentation

    def predict_many(self, motions: Sequence[Motion]) -> list[Segmentation]:
        """Predictions in input order, at most ``concurrency`` requests in flight."""
        if len(motions) <= 1 or self.concurrency <= 1:
            return [self.predict(m) for m in motions]
        self._prepare()
        with ThreadPoolExecutor(max_workers=min(self.concurrency, len(motions))) as pool:
            return list(pool.map(self.predict, motions))

    def predict_detailed(self, motion: Motion) -> LLMResult:
        backend, builder = self._prepare()
        if len(motion) == 0:
            raise PicksegError(motion.path, "empty motion: nothing to segment")
        prompt = builder.fit(motion, backend, self.max_tokens)
        local = backend.name == "local"  # a grammar: bound the list and the indices too
        schema = segmentation_schema(LOCAL_MAX_SEGMENTS if local else None, len(motion) if local else None,
                                     labels=builder.answer_labels)
        messages = prompt.messages
        call_ids: list[int] = []
        error: ReplyError | None = None
        for attempt in range(2):
            reply = self._call(backend, messages, schema, motion)
            call_ids.append(reply.call_id)
            try:
                segments, repairs = repair(parse_reply(reply.text, builder.answer_labels), len(motion),
                                           builder.answer_labels)
            except ValueError as exc:  # a ReplyError, or a triple no segment can hold: ask again
                error = exc if isinstance(exc, ReplyError) else ReplyError(str(exc))
                self._log().set_repairs(reply.call_id, [], error=f"invalid answer: {exc}")
                if attempt == 0:
                    with self._lock:
                        self.usage_["reasks"] += 1
                    retry = builder.templates.render("retry", error=str(exc), last_index=len(motion) - 1,
                                                     labels=", ".join(builder.answer_labels))
                    messages = messages + [{"role": "assistant", "content": reply.text},
                                           {"role": "user", "content": retry}]
                continue
            self._log().set_repairs(reply.call_id, repairs)
            seg = Segmentation(segments, len(motion), motion.rate_hz,
                               method=f"llm:{self.approach}:{self.llm}", recording=motion.name,
                               notes=prompt.notes + [f"repaired: {r}" for r in repairs])
            return LLMResult(seg, reply.text, call_ids, prompt, repairs)
        raise PicksegError(motion.path, f"the model's answer is not a valid segmentation after one "
                           f"retry: {error}")

    # -- internals ----------------------------------------------------------------------------
    def _prepare(self) -> tuple[Backend, PromptBuilder]:
        with self._lock:
            if self._backend is None:
                self._backend = make_backend(self.llm, self.base_url, timeout=self.timeout,
                                             max_retries=self.max_retries, seed=self.seed,
                                             context_window=self.context_window)
            if self._builder is None:
                self._builder = PromptBuilder(check_approach(self.approach), self.encoding,
                                              Templates(self.prompt_dir), self.examples_,
                                              self.corrections or (), self.per_label)
                self.vocabulary_ = self._builder.vocabulary
            return self._backend, self._builder

    def _log(self) -> CallLog:
        return CallLog(self.log_path)

    def _call(self, backend: Backend, messages: list[dict], schema: dict, motion: Motion) -> Completion:
        """Ask the backend, or answer from the log when an identical request was answered."""
        params = {"schema": schema, "max_tokens": self.max_tokens, "temperature": self.temperature,
                  "seed": self.seed}
        ident = backend.name if not getattr(backend, "base_url", None) else f"{backend.name}@{backend.base_url}"
        h = request_hash(ident, backend.model, messages, params)
        log = self._log()
        meta = dict(approach=self.approach, encoding=self.encoding, recording=motion.name)
        hit = None if self.no_cache else log.lookup(h)
        if hit is not None:
            cid = log.add(backend=backend.name, model=hit.model, params=params, messages=messages,
                          req_hash=h, response=hit.response, prompt_tokens=hit.prompt_tokens,
                          completion_tokens=hit.completion_tokens, latency_s=0.0, cached=True, **meta)
            with self._lock:
                self.usage_["cached"] += 1
            return Completion(hit.response, hit.prompt_tokens or 0, hit.completion_tokens or 0,
                              hit.model, cached=True, call_id=cid)
        try:
            reply = backend.complete(messages, schema=schema, max_tokens=self.max_tokens,
                                     temperature=self.temperature, seed=self.seed)
        except PicksegError as exc:
            log.add(backend=backend.name, model=backend.model, params=params, messages=messages,
                    req_hash=h, response=None, error=str(exc), **meta)
            raise
        sent = reply.extra.get("sent")  # what the server accepted (response_format, seed), as logged
        reply.call_id = log.add(backend=backend.name, model=reply.model or backend.model,
                                params={**params, "sent": sent} if sent else params,
                                messages=messages, req_hash=h, response=reply.text,
                                prompt_tokens=reply.prompt_tokens,
                                completion_tokens=reply.completion_tokens,
                                latency_s=round(reply.latency_s, 4), **meta)
        with self._lock:
            self.usage_["calls"] += 1
            self.usage_["prompt_tokens"] += reply.prompt_tokens
            self.usage_["completion_tokens"] += reply.completion_tokens
        return reply
