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

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.middleware.trustedhost import TrustedHostMiddleware

from ..errors import PicksegError
from .evaluation import evaluate
from .paths import PathRefused, Root
from .workspace import METHOD_PARAMS, Workspace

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
    """ASGI middleware: refuse a body over ``limit`` bytes with 413, however it is sent."""

    def __init__(self, app, limit: int) -> None:
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = dict(scope.get("headers") or [])
        declared = headers.get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > self.limit):
            return await _too_large(self.limit)(scope, receive, send)
        seen = 0

        async def bounded_receive():
            nonlocal seen
            message = await receive()
            if message["type"] == "http.request":
                seen += len(message.get("body", b""))
                if seen > self.limit:
                    raise _BodyTooLarge
            return message

        try:
            await self.app(scope, bounded_receive, send)
        except _BodyTooLarge:
            await _too_large(self.limit)(scope, receive, send)


class _BodyTooLarge(Exception):
    pass


def _too_large(limit: int) -> JSONResponse:
    return JSONResponse({"error": f"request body over {limit} bytes"}, status_code=413)


def _allowed_hosts(host: str) -> list[str]:
    if host in ("0.0.0.0", "::", ""):
        return ["*"]
    return sorted({host, *LOOPBACK_NAMES})


def create_app(directory: str | Path, *, host: str = "127.0.0.1", feedback_path: Path | None = None,
               input: str = "auto", rate_hz: float = 20.0, sigma_s: float = 0.1, frame: str | None = None,
               max_body: int = MAX_BODY_BYTES) -> FastAPI:
    """The review-and-correct app serving ``directory`` (raises PicksegError if it is no directory)."""
    ws = Workspace(Root(directory), feedback_path=feedback_path, input=input, rate_hz=rate_hz,
                   sigma_s=sigma_s, frame=frame)
    app = FastAPI(title="pickseg review", docs_url=None, redoc_url=None, openapi_url=None)
    app.state.workspace = ws
    app.add_middleware(TrustedHostMiddleware, allowed_hosts=_allowed_hosts(host))
    app.add_middleware(BodyLimit, limit=max_body)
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
            for m, spec in METHOD_PARAMS.items()}}

    @app.get("/api/recordings")
    def recordings() -> dict:
        return {"recordings": ws.recordings()}

    @app.get("/api/recording")
    def recording(path: str) -> dict:
        return ws.recording(path)

    @app.post("/api/segment")
    def segment(req: SegmentRequest) -> dict:
        return ws.segment(req.path, req.method, req.params)

    @app.post("/api/parse")
    def parse(req: ParseRequest) -> dict:
        return ws.parse_text(req.path, req.text)

    @app.post("/api/save")
    def save(req: SaveRequest) -> dict:
        return ws.save(req.path, [s.model_dump() for s in req.segments], req.base)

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
