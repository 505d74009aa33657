"""Any OpenAI-compatible chat-completions server through the official ``openai`` client.

OpenAI itself, Ollama, vLLM, llama.cpp's server, LM Studio: they differ only in base URL and
model name. The SDK's own retries are switched off and done here, so that the policy —
exponential back-off on 429/5xx/timeouts, honouring ``Retry-After`` — is explicit and tested.
"""

from __future__ import annotations

import email.utils
import os
import time

from ....errors import PicksegError
from .base import Backend, Completion

# context windows of models people name most; anything else defaults to 8192 (override it)
_KNOWN_CONTEXT = {
    "gpt-4-turbo": 128_000, "gpt-4o": 128_000, "gpt-4o-mini": 128_000, "gpt-4.1": 1_000_000,
    "gpt-4.1-mini": 1_000_000, "gpt-4": 8192, "gpt-3.5-turbo": 16_385, "o3": 200_000,
    "o4-mini": 200_000,
}
PLACEHOLDER_KEY = "sk-no-key-required"


def retry_after_seconds(headers) -> float | None:
    """Seconds a server asks us to wait: ``Retry-After`` (seconds or HTTP date) or ``retry-after-ms``."""
    if headers is None:
        return None
    ms = headers.get("retry-after-ms")
    if ms:
        try:
            return max(float(ms) / 1000.0, 0.0)
        except ValueError:
            pass
    value = headers.get("retry-after")
    if not value:
        return None
    try:
        return max(float(value), 0.0)
    except ValueError:
        parsed = email.utils.parsedate_to_datetime(value) if value else None
        if parsed is None:
            return None
        return max(parsed.timestamp() - time.time(), 0.0)


class OpenAIBackend(Backend):
    """Chat completions over HTTP; the key travels as a bearer token (a placeholder if none)."""

    name = "openai"

    def __init__(
        self, model: str, base_url: str | None = None, api_key: str | None = None,
        timeout: float = 60.0, max_retries: int = 4, backoff_s: float = 1.0,
        max_backoff_s: float = 30.0, context_window: int | None = None,
    ) -> None:
        if not model:
            raise PicksegError(None, "--llm openai:MODEL needs a model name, e.g. openai:gpt-4-turbo")
        self.model = model
        self.base_url = base_url or os.environ.get("OPENAI_BASE_URL") or None
        self.api_key = api_key or os.environ.get("OPENAI_API_KEY") or PLACEHOLDER_KEY
        self.timeout = float(timeout)
        self.max_retries = int(max_retries)
        self.backoff_s = float(backoff_s)
        self.max_backoff_s = float(max_backoff_s)
        self.context_window = int(context_window or _KNOWN_CONTEXT.get(model, 8192))
        self.supports_schema = True
        self._client = None

    @property
    def where(self) -> str:
        return self.base_url or "https://api.openai.com/v1"

    def _get_client(self):
        if self._client is None:
            import openai

            self._client = openai.OpenAI(api_key=self.api_key, base_url=self.base_url,
                                         timeout=self.timeout, max_retries=0)
        return self._client

    def complete(self, messages, *, schema=None, max_tokens=512, temperature=0.0, seed=0):
        import openai

        kwargs = dict(model=self.model, messages=messages, max_tokens=max_tokens,
                      temperature=temperature, seed=seed)
        if schema is not None and self.supports_schema:
            kwargs["response_format"] = {
                "type": "json_schema",
                "json_schema": {"name": "segmentation", "schema": schema, "strict": True},
            }
        attempt = 0
        while True:
            t0 = time.perf_counter()
            try:
                resp = self._get_client().chat.completions.create(**kwargs)
                return self._completion(resp, time.perf_counter() - t0)
            except openai.BadRequestError as exc:
                if "response_format" in kwargs:  # server does not do JSON schema: plain text
                    self.supports_schema = False
                    kwargs.pop("response_format")
                    continue
                raise PicksegError(self.where, f"the server refused the request: {_detail(exc)}") from None
            except openai.AuthenticationError as exc:
                raise PicksegError(self.where, "authentication failed (set OPENAI_API_KEY): "
                                   f"{_detail(exc)}") from None
            except (openai.APITimeoutError, openai.APIConnectionError,
                    openai.APIResponseValidationError, openai.APIStatusError, ValueError) as exc:
                status = getattr(exc, "status_code", None)
                transient = status is None or status == 429 or status >= 500 or status == 408
                if not transient or attempt >= self.max_retries:
                    raise PicksegError(self.where, f"{_what(exc)} after {attempt + 1} attempt(s)") from None
                response = getattr(exc, "response", None)
                wait = retry_after_seconds(getattr(response, "headers", None))
                if wait is None:
                    wait = self.backoff_s * 2 ** attempt
                time.sleep(min(wait, self.max_backoff_s))
                attempt += 1

    def _completion(self, resp, latency: float) -> Completion:
        if isinstance(resp, str) or not getattr(resp, "choices", None):
            raise ValueError("malformed reply (not a chat completion)")
        text = resp.choices[0].message.content or ""
        usage = getattr(resp, "usage", None)
        return Completion(
            text=text,
            prompt_tokens=int(getattr(usage, "prompt_tokens", 0) or 0),
            completion_tokens=int(getattr(usage, "completion_tokens", 0) or 0),
            model=getattr(resp, "model", None) or self.model,
            raw=resp.model_dump() if hasattr(resp, "model_dump") else None,
            latency_s=latency,
        )


def _detail(exc) -> str:
    body = getattr(exc, "body", None)
    if isinstance(body, dict):
        msg = body.get("message") or (body.get("error") or {}).get("message") if isinstance(
            body.get("error", {}), dict) else body.get("error")
        if msg:
            return str(msg)
    return str(exc).splitlines()[0][:200]


def _what(exc) -> str:
    import openai

    if isinstance(exc, openai.APITimeoutError):
        return "the request timed out"
    if isinstance(exc, openai.APIConnectionError):
        return "could not connect"
    if isinstance(exc, openai.APIStatusError):
        return f"the server answered HTTP {exc.status_code}"
    return f"the server sent a malformed reply ({str(exc)[:120]})"
