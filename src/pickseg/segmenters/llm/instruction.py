"""A language model reads the farmer's sentence (``--method guided --parse-with-llm``).

The deterministic parser of :mod:`pickseg.segmenters.instructions` knows a fixed list of
synonyms; a model also understands "give it a quarter turn, then draw it towards you". Its answer
is constrained to the vocabulary's primitives (Table I's five, described, or a user's own, by
name), logged and cached like every other call, and the built-in parser is the fallback when the
answer names none.
"""

from __future__ import annotations

import json
import re
from typing import Sequence

from ...io import jsonsafe
from ...types import LABELS
from .backends import make_backend
from .log import CallLog, request_hash

SYSTEM = (
    "You turn a fruit picker's instruction into the ordered list of primitive actions it asks for. "
    "The only primitives are: pull (move the fruit straight away from the branch), slide (move it "
    "sideways or up/down), swing (swing it like a pendulum about the stem), tilt (bend it about a "
    "horizontal axis), twist (rotate it about the stem axis). List them in the order they are to be "
    'done, repeating one if it is done twice. Answer only JSON: {"primitives": ["twist", "pull"]}.'
)

def schema(vocabulary: Sequence[str] = LABELS) -> dict:
    """The answer's JSON schema: a non-empty list of the vocabulary's names."""
    return {
        "type": "object",
        "properties": {"primitives": {"type": "array", "items": {"type": "string", "enum": list(vocabulary)},
                                      "minItems": 1}},
        "required": ["primitives"],
    }


SCHEMA = schema(LABELS)


def system_prompt(vocabulary: Sequence[str] = LABELS) -> str:
    """Table I's primitives are described; a user's own can only be listed by name."""
    if tuple(vocabulary) == LABELS:
        return SYSTEM
    example = json.dumps({"primitives": list(vocabulary[:2])})
    return ("You turn an instruction into the ordered list of primitive actions it asks for. The only "
            f"primitives are: {', '.join(vocabulary)}. List them in the order they are to be done, "
            f"repeating one if it is done twice. Answer only JSON: {example}.")


def parse_primitives(text: str, vocabulary: Sequence[str] = LABELS) -> list[str]:
    """The primitives of a reply: the JSON list when there is one, else the names in text order."""
    known = set(vocabulary)
    match = re.search(r"\{.*\}", text, re.S)
    if match:
        try:
            items = jsonsafe.loads(match.group(0)).get("primitives", [])
            seq = [str(x).strip() for x in items if isinstance(x, str)]
            seq = [x if x in known else x.lower() for x in seq]
            if seq and all(s in known for s in seq):
                return seq
        except (ValueError, AttributeError):  # not JSON, or beyond the limits JSON is read with
            pass
    by_lower = {name.lower(): name for name in vocabulary}
    names = sorted(by_lower, key=len, reverse=True)  # the longest name first: move_obj before move
    found = re.findall(r"(?<![\w\-])(?<!\w\.)(" + "|".join(map(re.escape, names)) + r")(?![\w\-]|\.\w)", text, re.I)
    return [by_lower[x.lower()] for x in found]


def sequence_from_llm(instruction: str, llm: str, base_url: str | None = None, log_path=None,
                      no_cache: bool = False, timeout: float = 60.0,
                      vocabulary: Sequence[str] = LABELS) -> list[str]:
    """Ask the model for the instruction's primitives (empty list when its answer names none)."""
    backend = make_backend(llm, base_url, timeout=timeout)
    messages = [{"role": "system", "content": system_prompt(vocabulary)}, {"role": "user", "content": instruction}]
    answer = schema(vocabulary)
    params = {"schema": answer, "max_tokens": 60, "temperature": 0.0, "seed": 0}
    ident = backend.name if not getattr(backend, "base_url", None) else f"{backend.name}@{backend.base_url}"
    h = request_hash(ident, backend.model, messages, params)
    log = CallLog(log_path)
    hit = None if no_cache else log.lookup(h)
    if hit is not None:
        log.add(backend=backend.name, model=hit.model, params=params, messages=messages, req_hash=h,
                response=hit.response, latency_s=0.0, cached=True, approach="instruction")
        return parse_primitives(hit.response or "", vocabulary)
    reply = backend.complete(messages, schema=answer, max_tokens=60, temperature=0.0, seed=0)
    log.add(backend=backend.name, model=reply.model or backend.model, params=params, messages=messages,
            req_hash=h, response=reply.text, prompt_tokens=reply.prompt_tokens,
            completion_tokens=reply.completion_tokens, latency_s=round(reply.latency_s, 4),
            approach="instruction")
    return parse_primitives(reply.text, vocabulary)
