"""Every shell command in the README runs as written, in order, in a fresh folder.

``pickseg`` and ``python`` resolve to this checkout; ``scripts/`` is the checkout's, and
``../shared`` the project's shared data beside it (commands that read it are skipped where it is
absent, as in a lone clone). Skipped too, and why: installing (``pip install``, ``bash scripts/…``: that is what this suite runs in), the page
server (``pickseg serve`` runs until stopped) and language-model calls (``--llm``: a model file
or a network server; their own tests cover them). A comment ``# → TEXT`` after a command that
prints the paper's form must be exactly what it printed.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKIP = (re.compile(r"^(pip|bash scripts/)"), re.compile(r"^pickseg serve\b"), re.compile(r"--llm\b"),
        re.compile(r"OPENAI_API_KEY"))

pytestmark = pytest.mark.slow


def readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    lines = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        block = re.sub(r"\\\n\s*", " ", block)  # a command continued with a backslash is one command
        lines += [ln.strip() for ln in block.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    return lines


def _split_comment(line: str) -> tuple[str, str]:
    """The command as written and its trailing comment (the first " #" outside quotes)."""
    cut = line.find(" #")
    while cut >= 0:
        try:
            shlex.split(line[:cut])
            break
        except ValueError:  # inside quotes: look further
            cut = line.find(" #", cut + 1)
    return (line[:cut], line[cut + 2:].strip()) if cut >= 0 else (line, "")


def test_readme_has_commands_to_run():
    cmds = readme_commands()
    assert any(c.startswith("pickseg example") for c in cmds)
    assert sum(not any(p.search(c) for p in SKIP) for c in cmds) >= 15


def test_every_readme_command_runs_verbatim(tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, body in (("pickseg", f'exec "{sys.executable}" -m pickseg "$@"'),
                       ("python", f'exec "{sys.executable}" "$@"')):
        (bin_dir / name).write_text(f"#!/bin/sh\n{body}\n")
        (bin_dir / name).chmod(0o755)
    work = tmp_path / "clone"
    work.mkdir()
    (work / "scripts").symlink_to(ROOT / "scripts")
    shared = ROOT.parent / "shared"
    if shared.is_dir():
        (tmp_path / "shared").symlink_to(shared)
    env = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", MPLBACKEND="Agg",
               PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""),
               PICKSEG_HOME=str(tmp_path / "home"))
    ran = 0
    for line in readme_commands():
        if any(p.search(line) for p in SKIP) or ("../shared/" in line and not shared.is_dir()):
            continue
        command, comment = _split_comment(line)
        res = subprocess.run(["bash", "-c", command], cwd=work, env=env, capture_output=True, text=True,
                             timeout=300)
        assert res.returncode == 0, f"README command failed: {line}\n{res.stderr[-2000:]}"
        expected = comment.split("→", 1)[1].strip() if "→" in comment else ""
        if "(Index" in expected:
            assert res.stdout.strip() == expected, f"{line}\nprinted {res.stdout.strip()!r}"
        ran += 1
    assert ran >= 15
