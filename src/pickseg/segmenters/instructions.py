"""From a farmer's sentence to the sequence of primitives it asks for.

"To detach the fruit, you firstly have to twist it and then pull it from the branch." names
twist then pull. The parser is deterministic: a synonym table maps verbs to primitives, verbs are
read in text order, and the two ways English reverses order ("pull it after twisting it",
"before pulling, twist it") are undone. "twice"/"two times" repeats the verb before it.
"""

from __future__ import annotations

import re

from ..errors import PicksegError
from ..types import LABELS

# stems: matched at the start of a word, so "twisting", "twisted", "rotates" all count
SYNONYMS: dict[str, tuple[str, ...]] = {
    "twist": ("twist", "rotat", "turn", "spin", "screw", "unscrew", "roll", "wring"),
    "tilt": ("tilt", "bend", "tip", "lean", "inclin", "pitch", "nod", "cock"),
    "pull": ("pull", "yank", "tug", "draw", "extract", "pluck", "jerk", "drag"),
    "slide": ("slid", "shift", "glid", "slip", "push", "nudg", "translat", "sideways"),
    "swing": ("swing", "swung", "sway", "wav", "rock", "oscillat", "wag", "pendul"),
}
# words that look like a stem but are not that verb
_NOT = {"turnip", "drawer", "drawers", "rocket", "pushover", "tips", "rolling"}
_REPEAT = {"twice": 2, "thrice": 3}
_WORD = re.compile(r"[a-z]+")


def _primitive_of(word: str) -> str | None:
    if word in _NOT:
        return None
    for label, stems in SYNONYMS.items():
        if any(word.startswith(s) for s in stems):
            return label
    return None


def parse_instruction(text: str) -> list[str]:
    """The primitives a sentence asks for, in the order they are to be done.

    Raises PicksegError when the sentence names none of them.
    """
    seq: list[str] = []
    for sentence in re.split(r"[.;!?\n]+", text.lower()):
        seq.extend(_parse_sentence(sentence))
    if not seq:
        raise PicksegError(
            None,
            f"instruction {text!r} names no primitive (use words such as {', '.join(LABELS)}, "
            "rotate, bend, yank, shift, sway)",
        )
    return seq


def _parse_sentence(sentence: str) -> list[str]:
    words = _WORD.findall(sentence)
    found: list[tuple[int, str]] = []  # (word position, label)
    for i, w in enumerate(words):
        label = _primitive_of(w)
        if label is not None:
            if w == "sideways" and found:
                continue  # "move it sideways" after a verb already counted
            found.append((i, label))
        elif w in _REPEAT and found:
            found.extend([found[-1]] * (_REPEAT[w] - 1))
        elif w == "times" and i > 0 and words[i - 1] in ("two", "three") and found:
            found.extend([found[-1]] * ({"two": 2, "three": 3}[words[i - 1]] - 1))
    labels = [lab for _, lab in found]
    if len(found) == 2:
        pos = [p for p, _ in found]
        # "A after B" → B, A ; "before B, A" → A, B
        between = words[pos[0] + 1 : pos[1]]
        if "after" in between and "then" not in between:
            labels.reverse()
        elif "before" in words[: pos[0]] and "then" not in between:
            labels.reverse()
    return labels
