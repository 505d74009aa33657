"""The one small interface every language-model backend implements.

A backend turns chat messages into a :class:`Completion`; it also counts tokens and states its
context window, so the prompt builder can fit a prompt before sending it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

_TOKEN_PIECES = re.compile(r"\d{1,3}|[A-Za-z]+|[^\sA-Za-z\d]")


def estimate_tokens(text: str) -> int:
    """A BPE-like count without a tokenizer: words, 1–3 digit runs and symbols are one token each.

    GPT-4's tokenizer splits numbers into groups of up to three digits and most English words
    into one token, so this errs slightly high — the safe side when fitting a context window.
    """
    return len(_TOKEN_PIECES.findall(text))


@dataclass
class Completion:
    """A model's reply with its accounting (tokens as the server or tokenizer reports them)."""

    text: str
    prompt_tokens: int = 0
    completion_tokens: int = 0
    model: str = ""
    raw: Any = None
    cached: bool = False
    latency_s: float = 0.0
    call_id: int | None = None
    extra: dict = field(default_factory=dict)


class Backend:
    """Base class: subclasses set ``name``/``model``/``context_window`` and implement ``complete``."""

    name = "base"
    model = ""
    context_window = 8192
    supports_schema = True

    def complete(
        self, messages: list[dict], *, schema: dict | None = None, max_tokens: int = 512,
        temperature: float = 0.0, seed: int = 0,
    ) -> Completion:  # pragma: no cover - abstract
        raise NotImplementedError

    def count_tokens(self, text: str) -> int:
        return estimate_tokens(text)

    def count_messages(self, messages: list[dict]) -> int:
        """Tokens of a chat prompt: the contents plus a few per message for the chat template."""
        return sum(self.count_tokens(m["content"]) + 6 for m in messages) + 3

    @property
    def spec(self) -> str:
        return f"{self.name}:{self.model}" if self.model else self.name
