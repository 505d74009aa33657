"""A method's parameters as data, so that one specification serves every way of setting them.

Each estimator lists its constructor parameters in ``PARAMS``; the command line builds its flags
from them (``cli/methods.py``), ``evaluate`` its method specs and the page its method form, and
the contract test checks them against the ``__init__`` signature. The default is read from that
signature (:func:`param_specs`), so it is written once.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, replace
from typing import Any, Callable

_NO_DEFAULT = inspect.Parameter.empty


@dataclass(frozen=True)
class Param:
    """One constructor parameter of a method.

    name: the keyword of ``__init__`` (and the name library messages use).
    type: reads the value from text (a flag, a form field); ValueError says what is wrong.
        None: not settable from text (an estimator, a list of corrections).
    help: one line saying what it does and why one would change it.
    choices: the allowed values, when they are few.
    flag: the command-line flag that sets it (None: library only). Methods that share a flag
        (``--seed``, ``--llm-base-url``) share its value.
    metavar: the flag's placeholder in ``--help``.
    page: offered on the review page's method form.
    several: ``evaluate`` may compare several values at once (one method column each).
    default: filled in from the ``__init__`` signature by :func:`param_specs`.
    """

    name: str
    type: Callable[[str], Any] | None = str
    help: str = ""
    choices: tuple[str, ...] | None = None
    flag: str | None = None
    metavar: str | None = None
    page: bool = False
    several: bool = False
    default: Any = None

    @property
    def dest(self) -> str:
        """The attribute a parsed command line keeps the value in (the flag's name)."""
        return self.flag.lstrip("-").replace("-", "_") if self.flag else self.name

    def read(self, text: str) -> Any:
        """The value ``text`` names, checked against ``choices`` (ValueError when it is not one)."""
        if self.type is None:
            raise ValueError(f"{self.name} cannot be given as text")
        value = self.type(text)
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{text!r}: choose from {', '.join(self.choices)}")
        return value


def param_specs(cls: type) -> tuple[Param, ...]:
    """``cls.PARAMS`` with each default taken from ``cls.__init__`` (the one place it is written)."""
    sig = inspect.signature(cls.__init__).parameters
    out = []
    for p in getattr(cls, "PARAMS", ()):
        default = sig[p.name].default if p.name in sig else _NO_DEFAULT
        out.append(replace(p, default=None if default is _NO_DEFAULT else default))
    return tuple(out)


# -- readers of text (plain ValueError messages; the command line turns them into usage errors) --
def at_least(minimum: int, what: str) -> Callable[[str], int]:
    """A reader of integers of at least ``minimum``; ``what`` says so in the message."""
    def read(text: str) -> int:
        try:
            value = int(text)
        except (TypeError, ValueError):
            raise ValueError(f"{text!r} is not an integer") from None
        if value < minimum:
            raise ValueError(f"must be {what}, got {value}")
        return value
    read.__name__ = f"int_at_least_{minimum}"
    return read


positive_int = at_least(1, "a positive integer")
non_negative_int = at_least(0, "0 or more")


def positive_seconds(text: str) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ValueError(f"{text!r} is not a number") from None
    if not value > 0 or value == float("inf"):
        raise ValueError(f"must be a positive number of seconds, got {text}")
    return value


def flag_bool(text: str) -> bool:
    """A switch: a flag that is present, or ``true``/``false`` in a form."""
    if isinstance(text, bool):
        return text
    low = str(text).strip().lower()
    if low in ("1", "true", "yes", "on"):
        return True
    if low in ("0", "false", "no", "off", ""):
        return False
    raise ValueError(f"{text!r} is not true or false")


# -- parameters several methods share (one definition, one flag) ----------------------------------
SEED = Param("seed", int, "seed of the learned methods' augmentation (the same seed gives the same model)",
             flag="--seed", metavar="N")
BASE_URL = Param("base_url", str, "server for openai:MODEL, e.g. http://localhost:11434/v1 (Ollama); "
                 "overrides OPENAI_BASE_URL", flag="--llm-base-url", metavar="URL", page=True)
