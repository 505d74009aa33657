"""Language-model backends behind one interface, chosen by a spec string.

- ``openai:MODEL`` — any OpenAI-compatible server (OpenAI, Ollama, vLLM, llama.cpp server,
  LM Studio); ``OPENAI_API_KEY``/``OPENAI_BASE_URL`` as the SDK reads them, ``base_url`` overrides.
- ``local`` or ``local:PATH.gguf`` — llama-cpp-python in-process (default SmolLM2-135M).
"""

from __future__ import annotations

from ....errors import PicksegError, param
from .base import Backend, Completion, estimate_tokens

__all__ = ["Backend", "Completion", "estimate_tokens", "make_backend", "parse_spec"]


def parse_spec(spec: str) -> tuple[str, str]:
    """``'openai:gpt-4o'`` → ``('openai', 'gpt-4o')``; ``'local'`` → ``('local', '')``."""
    kind, _, rest = (spec or "").strip().partition(":")
    kind = kind.lower()
    if kind not in ("openai", "local"):
        raise PicksegError(None, f"unknown {param('llm', repr(spec))}: use openai:MODEL, local or local:PATH.gguf")
    if kind == "openai" and not rest:
        raise PicksegError(None, f"{param('llm', repr(spec))} names no model: use e.g. openai:gpt-4-turbo")
    return kind, rest


def make_backend(spec: str, base_url: str | None = None, *, timeout: float = 60.0,
                 max_retries: int = 4, seed: int = 0, context_window: int | None = None,
                 **kw) -> Backend:
    """Build the backend a ``--llm`` spec names (no network or model load happens here)."""
    kind, rest = parse_spec(spec)
    if kind == "openai":
        from .openai_backend import OpenAIBackend

        return OpenAIBackend(rest, base_url=base_url, timeout=timeout, max_retries=max_retries,
                             context_window=context_window, **kw)
    if base_url:
        raise PicksegError(None, f"{param('base_url')} applies to openai:MODEL, not to the local backend")
    from .local_backend import LocalBackend

    return LocalBackend(rest or None, n_ctx=context_window or 8192, seed=seed, **kw)
