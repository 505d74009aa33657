"""Confinement: every path the page names is a path inside the served directory.

The browser only ever sends paths relative to DIR (as the recording list gives them). Anything
else — ``..``, an absolute path, a drive letter, a percent-encoded traversal that a later decode
would turn into one, a NUL byte, or a symlink whose target lies outside DIR — is refused before
any file is opened.
"""

from __future__ import annotations

from pathlib import Path, PurePosixPath
from urllib.parse import unquote

from ..errors import PicksegError

MAX_PATH_CHARS = 1024


class PathRefused(PicksegError):
    """A requested path that is not a file inside the served directory (HTTP 403/404)."""

    def __init__(self, path: str, message: str, status: int = 403) -> None:
        super().__init__(path, message)
        self.status = status


class Root:
    """The served directory, resolved once; :meth:`resolve` maps client paths into it."""

    def __init__(self, directory: str | Path) -> None:
        path = Path(directory).expanduser()
        if not path.is_dir():
            raise PicksegError(directory, "not a directory")
        self.path = path.resolve(strict=True)

    def resolve(self, rel: str, *, must_exist: bool = True) -> Path:
        """The absolute path of ``rel`` inside the root, or :class:`PathRefused`."""
        if not isinstance(rel, str) or not rel:
            raise PathRefused(str(rel), "an empty path", 400)
        if len(rel) > MAX_PATH_CHARS:
            raise PathRefused(rel[:60] + "…", "path too long", 400)
        # The path is used as given, but every form a further decode could produce is checked
        # too, so "%2e%2e/" or "%252e%252e/" is refused rather than trusted to stay literal.
        forms, form = [rel], rel
        for _ in range(3):
            form = unquote(form)
            if form == forms[-1]:
                break
            forms.append(form)
        for form in forms:
            _check_form(rel, form)
        target = (self.path / PurePosixPath(rel)).resolve(strict=False)
        if not target.is_relative_to(self.path):  # a symlink pointing out
            raise PathRefused(rel, "path leads outside the served directory")
        if must_exist and not target.is_file():
            raise PathRefused(rel, "no such file in the served directory", 404)
        return target

    def relative(self, path: Path) -> str:
        """The client-side name of a path inside the root (POSIX separators)."""
        return path.resolve().relative_to(self.path).as_posix()


def _check_form(rel: str, form: str) -> None:
    if "\x00" in form or "\\" in form:
        raise PathRefused(rel, "path holds a NUL byte or a backslash")
    pure = PurePosixPath(form)
    if pure.is_absolute() or (len(form) > 1 and form[1] == ":"):
        raise PathRefused(rel, "absolute paths are refused; give a path relative to the served directory")
    if ".." in pure.parts:
        raise PathRefused(rel, "'..' is refused: paths must stay inside the served directory")
