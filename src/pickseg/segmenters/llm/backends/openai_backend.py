"""Any OpenAI-compatible chat-completions server through the official ``openai`` client.

OpenAI itself, Ollama, vLLM, llama.cpp's server, LM Studio: they differ only in base URL and
model name. The SDK's own retries are switched off and done here, so that the policy —
exponential back-off on 429/5xx/timeouts, honouring ``Retry-After`` — is explicit and tested.
"""

from __future__ import annotations

import email.utils
import os
import threading
import time

from ....errors import PicksegError, param
from .base import Backend, Completion
from .bounded import MAX_REPLY_BYTES, BoundedTransport, DeadlineExceeded, ReplyTooLarge, within

# context windows of models people name most; anything else defaults to 8192 (override it)
_KNOWN_CONTEXT = {
    "gpt-4-turbo": 128_000, "gpt-4o": 128_000, "gpt-4o-mini": 128_000, "gpt-4.1": 1_000_000,
    "gpt-4.1-mini": 1_000_000, "gpt-4": 8192, "gpt-3.5-turbo": 16_385, "o3": 200_000,
    "o4-mini": 200_000,
}
PLACEHOLDER_KEY = "sk-no-key-required"
# A server that lets a request time out seldom answers the next: a timed-out request is tried
# at most twice, so with the defaults (--llm-timeout 60) a hung server is given up after
# 2 × 60 s plus one back-off of 1 s. HTTP 429/5xx and refused connections get --llm-retries.
MAX_TIMEOUT_RETRIES = 1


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


# response_format modes, most capable first; a server that refuses one is asked with the next.
# "json_object" carries the schema too: llama-cpp-python's server (and llama.cpp's) turn it into
# a grammar; servers that know only plain JSON mode ignore the extra key.
FORMATS = ("json_schema", "json_object", "text")


def response_format(mode: str, schema: dict) -> dict | None:
    """The ``response_format`` body of a mode (``None``: plain text, nothing sent)."""
    if mode == "json_schema":
        return {"type": "json_schema",
                "json_schema": {"name": "segmentation", "schema": schema, "strict": True}}
    if mode == "json_object":
        return {"type": "json_object", "schema": schema}
    return None


class OpenAIBackend(Backend):
    """Chat completions over HTTP; the key travels as a bearer token (a placeholder if none).

    Servers differ in what they accept: the first refusal of ``response_format`` or ``seed``
    (HTTP 400/422, or a 500 whose message names the parameter, as llama-cpp-python's server
    sends) downgrades that parameter for this and every later request of the backend.
    """

    name = "openai"

    def __init__(
        self, model: str, base_url: str | None = None, api_key: str | None = None,
        timeout: float = 60.0, max_retries: int = 4, backoff_s: float = 1.0,
        max_backoff_s: float = 30.0, context_window: int | None = None,
        max_reply_bytes: int = MAX_REPLY_BYTES,
    ) -> None:
        if not model:
            raise PicksegError(None, f"{param('llm', 'openai:MODEL')} needs a model name, e.g. openai:gpt-4-turbo")
        self.model = model
        self.base_url = base_url or os.environ.get("OPENAI_BASE_URL") or None
        self.key_source = "argument" if api_key else ("OPENAI_API_KEY" if os.environ.get("OPENAI_API_KEY")
                                                     else None)
        self.api_key = api_key or os.environ.get("OPENAI_API_KEY") or PLACEHOLDER_KEY
        self.timeout = float(timeout)  # the whole exchange: connect, wait and read the reply
        self.max_reply_bytes = int(max_reply_bytes)
        self.max_retries = int(max_retries)
        self.backoff_s = float(backoff_s)
        self.max_backoff_s = float(max_backoff_s)
        self.context_window = int(context_window or _KNOWN_CONTEXT.get(model, 8192))
        self.format = FORMATS[0]
        self.sends_seed = True
        self._client = None
        self._downgrade = threading.Lock()

    @property
    def supports_schema(self) -> bool:
        return self.format != "text"

    @property
    def where(self) -> str:
        return self.base_url or "https://api.openai.com/v1"

    def _get_client(self):
        if self._client is None:
            import openai

            import httpx

            # no redirects: a key is only ever sent to the base URL itself
            http = httpx.Client(transport=BoundedTransport(self.timeout, self.max_reply_bytes),
                                timeout=self.timeout, follow_redirects=False)
            self._client = openai.OpenAI(api_key=self.api_key, base_url=self.base_url,
                                         timeout=self.timeout, max_retries=0, http_client=http)
        return self._client

    def _request(self, messages, schema, max_tokens, temperature, seed) -> dict:
        kwargs = dict(model=self.model, messages=messages, max_tokens=max_tokens,
                      temperature=temperature)
        if self.sends_seed:
            kwargs["seed"] = seed
        fmt = response_format(self.format, schema) if schema is not None else None
        if fmt is not None:
            kwargs["response_format"] = fmt
        return kwargs

    def complete(self, messages, *, schema=None, max_tokens=512, temperature=0.0, seed=0):
        import openai

        attempt, timeouts = 0, 0
        while True:
            kwargs = self._request(messages, schema, max_tokens, temperature, seed)
            t0 = time.perf_counter()
            try:
                client = self._get_client()
                resp = within(self.timeout, lambda: client.chat.completions.create(**kwargs))
                return self._completion(resp, time.perf_counter() - t0, kwargs)
            except ReplyTooLarge as exc:  # an SDK that lets transport errors through
                raise PicksegError(self.where, f"{exc} (cut there; is this a chat server?)") from None
            except DeadlineExceeded:
                timeouts += 1
                if timeouts > MAX_TIMEOUT_RETRIES or attempt >= self.max_retries:
                    raise PicksegError(self.where, f"the request timed out: no complete reply within "
                                       f"{param('timeout', f'{self.timeout:g}')} s, after {attempt + 1} "
                                       f"attempt(s) (raise {param('timeout')} for a slow model)") from None
                time.sleep(min(self.backoff_s * 2 ** attempt, self.max_backoff_s))
                attempt += 1
                continue
            except openai.AuthenticationError as exc:
                hint = (f"the key in {self.key_source} was refused" if self.key_source
                        else "no key was sent: set OPENAI_API_KEY")
                raise PicksegError(self.where, f"authentication failed (HTTP 401): {hint}; "
                                   f"the server said: {_detail(exc)}") from None
            except openai.PermissionDeniedError as exc:
                raise PicksegError(self.where, f"HTTP 403: the key (OPENAI_API_KEY) may not use model "
                                   f"{self.model!r}: {_detail(exc)}") from None
            except openai.NotFoundError as exc:
                raise PicksegError(self.where, f"HTTP 404: no model {self.model!r} here, or no "
                                   "chat-completions endpoint under this base URL (check "
                                   f"{param('llm', 'openai:MODEL')} and {param('base_url')}, which "
                                   "usually ends in /v1): "
                                   f"{_detail(exc)}") from None
            except (openai.APITimeoutError, openai.APIConnectionError,
                    openai.APIResponseValidationError, openai.APIStatusError, ValueError) as exc:
                status = getattr(exc, "status_code", None)
                if status is not None and self._drop_refused(exc, kwargs):
                    continue  # asked again at once with less; not a retry
                if isinstance(exc.__cause__, ReplyTooLarge):
                    raise PicksegError(self.where, f"{exc.__cause__} (cut there; is this a chat server?)") from None
                timed_out = isinstance(exc, openai.APITimeoutError)
                timeouts += timed_out
                transient = status is None or status == 429 or status >= 500 or status == 408
                if not transient or attempt >= self.max_retries or timeouts > MAX_TIMEOUT_RETRIES:
                    raise PicksegError(self.where, _failure(exc, attempt + 1, self.timeout)) from None
                response = getattr(exc, "response", None)
                wait = retry_after_seconds(getattr(response, "headers", None))
                if wait is None:
                    wait = self.backoff_s * 2 ** attempt
                time.sleep(min(wait, self.max_backoff_s))
                attempt += 1

    def _drop_refused(self, exc, kwargs: dict) -> bool:
        """Downgrade the parameter a refusal names; False when there is nothing left to drop."""
        status, msg = exc.status_code, _detail(exc).lower()
        named = [p for p in ("response_format", "seed") if p in kwargs
                 and (p in msg or (p == "response_format" and ("json_schema" in msg or "json_object" in msg)))]
        if not named and status in (400, 422) and "response_format" in kwargs:
            named = ["response_format"]  # unnamed refusal: our one non-standard-ish parameter
        if not named or status not in (400, 422, 500):
            return False
        with self._downgrade:  # concurrent requests may hit the same refusal
            if named[0] == "seed":
                self.sends_seed = False
            elif kwargs["response_format"]["type"] == self.format:
                self.format = FORMATS[FORMATS.index(self.format) + 1]
        return True

    def _completion(self, resp, latency: float, kwargs: dict) -> Completion:
        if isinstance(resp, str) or not getattr(resp, "choices", None):
            raise ValueError("malformed reply (not a chat completion)")
        message = resp.choices[0].message
        text = message.content or ""
        sent = {"response_format": kwargs.get("response_format", {}).get("type", "text"),
                "seed": "seed" in kwargs}
        if not text.strip():  # reasoning servers (vLLM, llama.cpp, Ollama) may answer only there
            extra = getattr(message, "model_extra", None) or {}
            for key in ("reasoning_content", "reasoning"):
                if isinstance(extra.get(key), str) and extra[key].strip():
                    text, sent["answer_from"] = extra[key], key
                    break
        usage = getattr(resp, "usage", None)
        return Completion(
            text=text,
            prompt_tokens=int(getattr(usage, "prompt_tokens", 0) or 0),
            completion_tokens=int(getattr(usage, "completion_tokens", 0) or 0),
            model=getattr(resp, "model", None) or self.model,
            raw=resp.model_dump() if hasattr(resp, "model_dump") else None,
            latency_s=latency,
            extra={"sent": sent},
        )


def _detail(exc) -> str:
    """The server's own words, on one line: ``error.message``, FastAPI's ``detail``, or the text."""
    body = getattr(exc, "body", None)
    msg = None
    if isinstance(body, dict):
        err = body.get("error")
        msg = body.get("message") or body.get("detail") or (
            err.get("message") if isinstance(err, dict) else err)
    text = " ".join(str(msg or exc).split())
    return text if len(text) <= 200 else text[:199] + "…"


def _failure(exc, attempts: int, timeout: float = 0.0) -> str:
    """One line saying what went wrong, how often it was tried, and what to check."""
    import openai

    tried = f"after {attempts} attempt(s)"
    if isinstance(exc, openai.APITimeoutError):
        limit = f" of {timeout:g} s each" if timeout else ""
        return f"the request timed out {tried}{limit} (raise {param('timeout')} for a slow model)"
    if isinstance(exc, openai.APIConnectionError):
        cause = exc.__cause__ or exc.__context__
        why = " (connection refused)" if "refused" in str(cause).lower() else ""
        return (f"could not connect{why} {tried}: is a server running at this base URL? "
                f"(set {param('base_url')} or OPENAI_BASE_URL)")
    if isinstance(exc, openai.APIStatusError):
        return f"the server answered HTTP {exc.status_code} {tried}: {_detail(exc)}"
    return f"the server sent a malformed reply {tried} ({' '.join(str(exc).split())[:120]})"
