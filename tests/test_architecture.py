"""The layering holds: no import cycles among pickseg's modules or between its packages.

Imports are read from the source (module level, inside functions and under TYPE_CHECKING
alike), since a lazy import is still a dependency a reader has to follow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pickseg

SRC = Path(pickseg.__file__).resolve().parent.parent


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for f in (SRC / "pickseg").rglob("*.py"):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (f, is_pkg)
    return out


def import_graph() -> dict[str, set[str]]:
    """module → the pickseg modules it imports (a parent package, always loaded first, is left out)."""
    mods = _modules()

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, (path, is_pkg) in mods.items():
        here = mod if is_pkg else mod.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = ".".join(here.split(".")[: len(here.split(".")) - node.level + 1])
                    target = base + ("." + node.module if node.module else "")
                else:
                    target = node.module or ""
                names = [target] + [f"{target}.{a.name}" for a in node.names]
            else:
                continue
            for name in names:
                dep = resolve(name) if name.split(".")[0] == "pickseg" else None
                if dep and dep != mod and not mod.startswith(dep + "."):
                    graph[mod].add(dep)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """The same edges between pickseg's top-level parts (``pickseg.io``, ``pickseg.types``, …)."""
    top = lambda m: ".".join(m.split(".")[:2])  # noqa: E731
    out: dict[str, set[str]] = {}
    for a, deps in graph.items():
        out.setdefault(top(a), set())
        out[top(a)] |= {top(b) for b in deps if top(b) != top(a)}
    return out


def test_the_graph_sees_known_imports():
    g = import_graph()
    assert "pickseg.io.loaders" in g["pickseg.io"]  # from .loaders import ...
    assert "pickseg.preprocess" in g["pickseg.io.loaders"]  # a lazy import inside a function
    assert "pickseg.types" in g["pickseg.feedback.store"]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles_between_modules():
    assert cycles(import_graph()) == []


def test_no_import_cycles_between_packages():
    # e.g. feedback imported segmenters (for Example) while segmenters imported feedback
    assert cycles(package_graph(import_graph())) == []


def test_lower_layers_do_not_import_upper_ones():
    pk = package_graph(import_graph())
    upper = {"pickseg.cli", "pickseg.web", "pickseg.evaluate"}
    for low in ("pickseg.types", "pickseg.errors", "pickseg.preprocess", "pickseg.io", "pickseg.metrics"):
        assert not pk[low] & (upper | {"pickseg.segmenters"}), (low, pk[low])
    for mid in ("pickseg.segmenters", "pickseg.feedback"):
        assert not pk[mid] & upper, (mid, pk[mid])


def _library_modules():
    return [(m, p) for m, (p, _) in _modules().items() if not m.startswith("pickseg.cli")]


def test_the_library_does_not_use_argparse():
    users = []
    for mod, path in _library_modules():
        for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(n, ast.Import) and any(a.name == "argparse" for a in n.names)) or (
                    isinstance(n, ast.ImportFrom) and n.module == "argparse"):
                users.append(mod)
    assert users == []


def test_library_errors_name_parameters_not_flags():
    """A flag is the command line's business: the library says `rate_hz`, the CLI shows --rate."""
    import re

    flag = re.compile(r"(?<![\w-])--[a-z]")
    found = []
    for mod, path in _library_modules():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "PicksegError":
                texts = [c.value for a in node.args for c in ast.walk(a)
                         if isinstance(c, ast.Constant) and isinstance(c.value, str)]
                found += [f"{mod}:{node.lineno}" for t in texts if flag.search(t)]
    assert found == []


def test_library_messages_name_parameters_not_flags():
    """Not only errors: a warning, a report note or a default such as ``option="--out"`` names
    the parameter too (the CLI shows it as the flag). Docstrings and a ``Param``'s ``flag=`` are
    the exceptions, and so is a whole command quoted for a person to type (``pickseg serve --x``)."""
    found = []
    for mod, path in _library_modules():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        skip = {id(n.body[0].value) for n in ast.walk(tree)
                if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
        skip |= {id(c) for n in ast.walk(tree) if isinstance(n, ast.keyword) and n.arg == "flag"
                 for c in ast.walk(n.value)}
        found += [f"{mod}:{c.lineno}: {c.value[:60]!r}" for c in ast.walk(tree)
                  if isinstance(c, ast.Constant) and isinstance(c.value, str) and id(c) not in skip
                  and _names_a_flag(c.value)]
    assert found == []


def test_the_message_check_catches_a_flag():
    """The check above can fail: a flag in a warning is found, a quoted command is not."""
    assert _names_a_flag("; --method examples learns them")
    assert not _names_a_flag("none: start it with pickseg serve --llm-base-url URL")
    assert not _names_a_flag("a--b, x-->y")


def _names_a_flag(text: str) -> bool:
    """A ``--flag`` outside a quoted ``pickseg COMMAND …`` line."""
    import re

    return re.search(r"(?<![\w-])--[a-z]", re.sub(r"pickseg [a-z]+\b[^;:()]*", "", text)) is not None
