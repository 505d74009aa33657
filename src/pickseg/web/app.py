"""The HTTP side of the page: a FastAPI app over a :class:`~pickseg.web.workspace.Workspace`.

Safe by default: every path goes through :class:`~pickseg.web.paths.Root`, request bodies are
capped, POSTs must be JSON (so another site cannot post a form at it), the Host header must name
the address served (no DNS rebinding), and every failure is a JSON ``{"error": ...}`` with a 4xx
or 500 status — the page shows the message; no stack trace ever leaves the server.
"""

from __future__ import annotations

import logging
from importlib import resources
from pathlib import Path
from typing import Sequence
from urllib.parse import urlsplit

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

from ..errors import PicksegError
from ..jsonsafe import JSONLimitError, check_limits
from ..io.options import InputOptions
from .evaluation import evaluate
from .paths import PathRefused, Root
from .workspace import Workspace

MAX_BODY_BYTES = 1_000_000
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]", "::1")
log = logging.getLogger("pickseg.web")

_STATIC = {  # the only files served besides the API: no path parameter, nothing to traverse
    "app.js": "application/javascript",
    "app.css": "text/css",
}
CSP = ("default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
       "script-src 'self'; connect-src 'self'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'")


class SegmentRequest(BaseModel):
    path: str = Field(max_length=1024)
    method: str = Field(max_length=32)
    params: dict[str, str] = Field(default_factory=dict)


class SegmentIn(BaseModel):
    label: str = Field(max_length=16)
    start: int
    end: int


class SaveRequest(BaseModel):
    path: str = Field(max_length=1024)
    segments: list[SegmentIn] = Field(max_length=10_000)
    base: str | None = Field(default=None, max_length=200)


class ParseRequest(BaseModel):
    path: str = Field(max_length=1024)
    text: str = Field(max_length=4000)


class MethodSpecIn(BaseModel):
    method: str = Field(max_length=32)
    params: dict[str, str] = Field(default_factory=dict)


class EvaluateRequest(BaseModel):
    methods: list[MethodSpecIn] = Field(min_length=1, max_length=8)


class BodyLimit:
    """ASGI middleware: read the whole body (at most ``limit`` bytes) before the app sees it.

    Over the limit is 413 however it is sent (Content-Length or chunked); a JSON body nested
    too deep or holding an endless number is 400 here, before any JSON parser recurses on it.
    """

    def __init__(self, app, limit: int) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        declared = headers.get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            return await _too_large(self.limit)(scope, receive, send)
        body, more = b"", True
        while more:
            message = await receive()
            if message["type"] != "http.request":  # the client went away
                return
            body += message.get("body", b"")
            more = message.get("more_body", False)
            if len(body) > self.limit:
                return await _too_large(self.limit)(scope, receive, send)
        if body and headers.get(b"content-type", b"").split(b";")[0].strip() == b"application/json":
            try:
                check_limits(body)
            except JSONLimitError as exc:
                return await _error(f"invalid request: the body is {exc}", 400)(scope, receive, send)
        replayed = False

        async def replay():
            nonlocal replayed
            if not replayed:
                replayed = True
                return {"type": "http.request", "body": body, "more_body": False}
            return await receive()

        await self.app(scope, replay, send)


class RequestGuard:
    """ASGI middleware: the Host must name the address served, and a state change must come
    from the page itself.

    Host stops DNS rebinding. A POST whose ``Origin`` (or ``Sec-Fetch-Site``) shows another
    site, or an opaque ``null`` origin, is refused: a foreign page cannot drive the API even
    with a JSON body. Clients that send no Origin (curl, scripts) are not browsers on a
    foreign page and are let through.
    """

    SAFE_METHODS = ("GET", "HEAD", "OPTIONS")

    def __init__(self, app, allowed_hosts: list[str]) -> None:
        self.app, self.any_host = app, "*" in allowed_hosts
        self.hosts = {h.lower() for h in allowed_hosts}

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1") for k, v in scope.get("headers") or []}
        host = headers.get("host", "")
        if not self.any_host and _host_name(host) not in self.hosts:
            return await _error(f"Host {host[:80]!r} is not the address this server answers on", 400)(
                scope, receive, send)
        if scope.get("method", "GET") not in self.SAFE_METHODS:
            refusal = _foreign(headers.get("origin"), headers.get("sec-fetch-site"), host)
            if refusal:
                return await _error(refusal, 403)(scope, receive, send)
        await self.app(scope, receive, send)


def _host_name(host: str) -> str:
    """``127.0.0.1:8765`` → ``127.0.0.1``; ``[::1]:8765`` → ``[::1]``."""
    host = host.strip().lower()
    if host.startswith("["):
        return host[: host.find("]") + 1] if "]" in host else host
    return host.rsplit(":", 1)[0] if host.count(":") == 1 else host


def _foreign(origin: str | None, fetch_site: str | None, host: str) -> str:
    """Why a state-changing request looks cross-site ("" when it does not)."""
    if fetch_site and fetch_site.lower() not in ("same-origin", "none"):
        return f"cross-site request refused (Sec-Fetch-Site: {fetch_site[:40]})"
    if origin is None:
        return ""
    parts = urlsplit(origin.strip())
    if origin.strip().lower() == "null" or parts.scheme not in ("http", "https") or \
            parts.netloc.lower() != host.strip().lower():
        return f"cross-origin request refused (Origin {origin[:80]!r} is not this page)"
    return ""


def _error(message: str, status: int) -> JSONResponse:
    return JSONResponse({"error": message}, status_code=status)


def _too_large(limit: int) -> JSONResponse:
    return _error(f"request body over {limit} bytes", 413)


def _allowed_hosts(host: str) -> list[str]:
    if host in ("0.0.0.0", "::", ""):
        return ["*"]
    return sorted({host, *LOOPBACK_NAMES})


def create_app(directory: str | Path, *, host: str = "127.0.0.1", feedback_path: Path | None = None,
               options: InputOptions | None = None, max_body: int = MAX_BODY_BYTES,
               llm_base_urls: Sequence[str] = ()) -> FastAPI:
    """The review-and-correct app serving ``directory`` (raises PicksegError if it is no directory).

    ``llm_base_urls``: the only chat servers a page request may name (the server's key goes
    to them); any other base URL from the page is refused.
    """
    ws = Workspace(Root(directory), feedback_path=feedback_path, options=options, llm_base_urls=llm_base_urls)
    app = FastAPI(title="pickseg review", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.workspace = ws
    app.add_middleware(BodyLimit, limit=max_body)
    app.add_middleware(RequestGuard, allowed_hosts=_allowed_hosts(host))  # outermost: runs first
    _install_error_handlers(app, ws.root.path)

    @app.middleware("http")
    async def guard(request: Request, call_next):
        if request.method == "POST" and request.headers.get("content-type", "").split(";")[0] != "application/json":
            return JSONResponse({"error": "POST bodies must be application/json"}, status_code=415)
        try:
            response = await call_next(request)
        except Exception as exc:  # noqa: BLE001 - the page gets one line, the console one line
            log.error("%s %s failed: %s: %s", request.method, request.url.path, type(exc).__name__, exc)
            response = JSONResponse({"error": f"internal error ({type(exc).__name__}: {exc})"}, status_code=500)
        response.headers["Content-Security-Policy"] = CSP
        response.headers["X-Content-Type-Options"] = "nosniff"
        response.headers["Referrer-Policy"] = "no-referrer"
        return response

    static = resources.files("pickseg.web") / "static"

    @app.get("/", include_in_schema=False)
    def index() -> Response:
        return Response((static / "index.html").read_bytes(), media_type="text/html; charset=utf-8")

    @app.get("/static/{name}", include_in_schema=False)
    def static_file(name: str) -> Response:
        if name == "plotly.min.js":
            return FileResponse(_plotly_js(), media_type="application/javascript",
                                headers={"Cache-Control": "max-age=86400"})
        if name == "style.js":  # the plots' colour table, so the page and the PNGs agree
            from ..plots.style import style_js

            return Response(style_js(), media_type="application/javascript")
        if name not in _STATIC:
            return JSONResponse({"error": "not found"}, status_code=404)
        return Response((static / name).read_bytes(), media_type=_STATIC[name])

    @app.get("/api/info")
    def info() -> dict:
        return {"root": ws.root.path.name, "methods": {
            m: {p: {"kind": k, "choices": c, "default": d} for p, (k, c, d) in spec.items()}
            for m, spec in ws.methods.specs().items()}}

    @app.get("/api/recordings")
    def recordings() -> dict:
        return {"recordings": ws.recordings()}

    @app.get("/api/recording")
    def recording(path: str) -> dict:
        return ws.recording(path)

    @app.post("/api/segment")
    def segment(req: SegmentRequest) -> dict:
        return ws.methods.segment(req.path, req.method, req.params)

    @app.post("/api/parse")
    def parse(req: ParseRequest) -> dict:
        return ws.corrections.parse_text(req.path, req.text)

    @app.post("/api/save")
    def save(req: SaveRequest) -> dict:
        return ws.corrections.save(req.path, [s.model_dump() for s in req.segments], req.base)

    @app.post("/api/evaluate")
    def run_evaluation(req: EvaluateRequest) -> dict:
        return evaluate(ws, [(m.method, m.params) for m in req.methods])

    return app


def _install_error_handlers(app: FastAPI, root: Path) -> None:
    prefix = str(root) + "/"

    def message(exc: Exception) -> str:  # names files as the page does: relative to DIR
        return str(exc).replace(prefix, "")

    @app.exception_handler(PicksegError)
    async def bad_input(_: Request, exc: PicksegError):
        status = exc.status if isinstance(exc, PathRefused) else 400
        return JSONResponse({"error": message(exc)}, status_code=status)

    @app.exception_handler(RequestValidationError)
    async def invalid(_: Request, exc: RequestValidationError):
        first = exc.errors()[0] if exc.errors() else {}
        where = ".".join(str(x) for x in first.get("loc", ()) if x != "body")
        return JSONResponse({"error": f"invalid request: {where}: {first.get('msg', 'bad value')}"}, status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(_: Request, exc: StarletteHTTPException):
        return JSONResponse({"error": str(exc.detail)}, status_code=exc.status_code)


def _plotly_js() -> Path:
    try:
        import plotly
    except ImportError:
        raise PicksegError(None, "plotly is not installed: pip install 'pickseg[web]'") from None
    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    if not path.is_file():
        raise PicksegError(None, f"{path}: plotly.min.js missing from the plotly package")
    return path
