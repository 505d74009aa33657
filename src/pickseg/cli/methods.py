"""The methods' flags, built from the registry's parameter specifications (one call per command).

Every parameter with a ``flag`` in :data:`pickseg.segmenters.REGISTRY` becomes that flag, once,
however many methods share it (``--seed``, ``--llm-base-url``); :func:`params_from_args` reads the
values back as keyword arguments of one method. A new method parameter needs no change here.
"""

from __future__ import annotations

import argparse

# --help sections for a method's own flags (the others join the command's options)
GROUPS = {"llm": "language model (--method llm)"}


def _default_text(value) -> str:
    if value is None or isinstance(value, bool):
        return ""
    return f" (default {value:g})" if isinstance(value, float) else f" (default {value})"


def _argtype(param, command: str, several: bool):
    """An argparse ``type=`` that reads one value (or, where ``several``, a comma-separated list)."""
    from ..errors import PicksegError

    choices = ", ".join(param.choices or ())

    def read(text: str):
        if not param.several:
            try:
                return param.read(text)
            except (ValueError, PicksegError) as exc:
                raise argparse.ArgumentTypeError(getattr(exc, "message", str(exc))) from None
        try:
            values = [param.read(t.strip()) for t in text.split(",") if t.strip()]
        except (ValueError, PicksegError):
            values = []
        if not values:
            raise argparse.ArgumentTypeError(f"{text!r}: choose from {choices} (comma-separated where several)")
        if len(values) > 1 and not several:
            raise argparse.ArgumentTypeError(f"{text!r}: {command} takes one {param.name} ({choices}); "
                                             "'pickseg evaluate' compares several")
        return ",".join(values)

    read.__name__ = param.name
    return read


def add_method_args(p: argparse.ArgumentParser, command: str, methods=None, several: bool = False) -> None:
    """The flags of ``methods`` (default: every registered one) on ``p``.

    ``several``: parameters marked ``several`` (``--approach``) take a comma-separated list, each
    value its own method column (``evaluate``).
    """
    from ..segmenters import REGISTRY

    chosen = [REGISTRY[m] for m in (methods or REGISTRY)]
    seen = {s for a in p._actions for s in a.option_strings}
    groups: dict[str, argparse._ArgumentGroup] = {}
    # methods with a section first, so a shared flag (--llm-base-url) is listed in it
    for method in sorted(chosen, key=lambda m: m.name not in GROUPS):
        for param in method.params:
            if not param.flag or param.flag in seen:
                continue
            seen.add(param.flag)
            where = p
            if method.name in GROUPS:
                where = groups.setdefault(method.name, p.add_argument_group(GROUPS[method.name]))
            help_text = param.help + _default_text(param.default)
            if param.several and several:
                help_text += "; several, comma-separated, e.g. " + ",".join(param.choices or ())
            if param.type is not None and param.type.__name__ == "flag_bool":
                where.add_argument(param.flag, dest=param.dest, action="store_true", help=help_text)
                continue
            where.add_argument(param.flag, dest=param.dest, default=param.default, help=help_text,
                               type=_argtype(param, command, several), metavar=param.metavar
                               or ("{" + ",".join(param.choices) + "}" if param.choices else None))
        if method.name == "llm":
            groups["llm"].add_argument(
                "--feedback-store", default=None, metavar="PATH",
                help="corrections for --approach feedback (default $PICKSEG_HOME/feedback.sqlite3)")


def params_from_args(method: str, args: argparse.Namespace) -> dict:
    """Keyword arguments of ``method``'s estimator from the parsed flags (first of several)."""
    from ..segmenters import REGISTRY

    if method not in REGISTRY:  # a method registered by other means has no flags
        return {}
    out = {}
    for param in REGISTRY[method].params:
        if param.flag and hasattr(args, param.dest):
            value = getattr(args, param.dest)
            out[param.name] = value.split(",")[0] if param.several and isinstance(value, str) else value
    return out


def several_from_args(method: str, name: str, args: argparse.Namespace) -> list[str]:
    """Every value a ``several`` flag names, in order (``--approach A,B,C,feedback`` → four)."""
    from ..segmenters import REGISTRY

    value = getattr(args, REGISTRY[method].param(name).dest)
    return value.split(",") if isinstance(value, str) else [value]


def flags() -> dict[str, str]:
    """Parameter name → its flag, for showing library messages in the command line's terms."""
    from ..segmenters import REGISTRY

    out: dict[str, str] = {}
    for method in REGISTRY.values():
        for param in method.params:
            if param.flag:
                out.setdefault(param.name, param.flag)
    return out


def methods_help() -> str:
    """The ``methods:`` section of an epilog: each registered method and what it does."""
    import textwrap

    from ..segmenters import DEFAULT_METHOD, REGISTRY

    width = max(len(n) for n in REGISTRY) + 2
    lines = ["methods:"]
    for name, method in REGISTRY.items():
        text = ("(default) " if name == DEFAULT_METHOD else "") + method.summary
        wrapped = textwrap.wrap(text, 92 - width - 2)
        lines.append(f"  {name:<{width}}{wrapped[0]}")
        lines += [" " * (width + 2) + w for w in wrapped[1:]]
    return "\n".join(lines) + "\n"
