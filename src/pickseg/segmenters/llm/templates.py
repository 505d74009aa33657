"""The prompts as editable text: one ``.md`` file per block, with ``{placeholders}``.

Users copy ``templates/`` and point ``--prompt-dir`` at their copy; a file missing there falls
back to the packaged one. Only known ``{names}`` are filled, so literal braces (the JSON example
in ``output.md``) need no escaping.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from ...errors import PicksegError, param

NAMES = ("role", "rules", "explanation", "encoding_raw", "encoding_summary", "examples", "example",
         "feedback", "correction", "output", "series", "retry")
_PLACEHOLDER = re.compile(r"\{(\w+)\}")


class Templates:
    """Template text by name, from ``prompt_dir`` when it has the file, else from the package."""

    def __init__(self, prompt_dir: str | Path | None = None) -> None:
        self.prompt_dir = Path(prompt_dir) if prompt_dir else None
        if self.prompt_dir is not None and not self.prompt_dir.is_dir():
            raise PicksegError(self.prompt_dir, f"{param('prompt_dir')} is not a directory")
        self._cache: dict[str, str] = {}

    def text(self, name: str) -> str:
        if name not in self._cache:
            own = self.prompt_dir / f"{name}.md" if self.prompt_dir else None
            if own is not None and own.is_file():
                try:
                    body = own.read_text(encoding="utf-8")
                except (OSError, UnicodeDecodeError) as exc:
                    raise PicksegError(own, f"cannot read the template: {exc}") from None
            else:
                body = (resources.files(__package__) / "templates" / f"{name}.md").read_text("utf-8")
            self._cache[name] = body.strip()
        return self._cache[name]

    def render(self, name: str, **values) -> str:
        """The template with each known ``{name}`` replaced; unknown braces are left as written."""
        return _PLACEHOLDER.sub(lambda m: str(values[m.group(1)]) if m.group(1) in values
                                else m.group(0), self.text(name))
