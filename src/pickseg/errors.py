"""The one error type users see.

Every refusal of bad input raises :class:`PicksegError` naming the file; the command line turns
it into ``pickseg: error: FILE: what is wrong`` and exit status 2, never a traceback. Harmless
defects are not errors: loaders repair them and list what they did in ``Recording.repairs``.
"""

from __future__ import annotations

from pathlib import Path


class PicksegError(Exception):
    """Bad input or bad usage, with the file it concerns (when there is one)."""

    def __init__(self, path: str | Path | None, message: str) -> None:
        self.path = None if path is None else str(path)
        self.message = message
        super().__init__(f"{self.path}: {message}" if self.path else message)



def param(name: str, value: object = None) -> str:
    """A parameter named in a message: ```name``` or ```name=value```.

    The library names its own parameters, not the command line's flags; the command line shows
    each as its flag (``--rate 5``, see ``cli/common.py:cli_text``), so one message serves the
    library, the command line and the page.
    """
    return f"`{name}`" if value is None else f"`{name}={value}`"
