"""From a farmer's sentence to the sequence of primitives it asks for.

"To detach the fruit, you firstly have to twist it and then pull it from the branch." names
twist then pull. The parser is deterministic: a synonym table maps verbs to primitives, verbs are
read in text order, and the two ways English reverses order ("pull it after twisting it",
"before pulling, twist it") are undone. "twice"/"two times" repeats the verb before it.

With a user's own vocabulary there are no synonyms to know: the sentence names the primitives
themselves, with spaces, ``_`` or ``-`` between their words alike ("approach forward, then
move obj table" names ``approach_forward`` then ``move_obj_table``); the longest name wins.
"""

from __future__ import annotations

import re

from typing import Callable, Sequence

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


_NAME_WORD = re.compile(r"[^\W_]+")

# a matcher reads the words from position i: (label, number of words it took), or None
Matcher = Callable[[list[str], int], "tuple[str, int] | None"]


def _synonym_matcher(words: list[str], i: int) -> tuple[str, int] | None:
    label = _primitive_of(words[i])
    return None if label is None else (label, 1)


def _name_matcher(vocabulary: Sequence[str]) -> Matcher:
    """Match the vocabulary's names as word sequences, longest first."""
    names = sorted(((tuple(_NAME_WORD.findall(n.lower())), n) for n in vocabulary), key=lambda x: -len(x[0]))

    def match(words: list[str], i: int) -> tuple[str, int] | None:
        for toks, name in names:
            if toks and tuple(words[i : i + len(toks)]) == toks:
                return name, len(toks)
        return None

    return match


def parse_instruction(text: str, vocabulary: Sequence[str] = LABELS) -> list[str]:
    """The primitives of ``vocabulary`` a sentence asks for, in the order they are to be done.

    Table I's vocabulary is read through its synonyms; any other by the primitives' names.
    Raises PicksegError when the sentence names none of them.
    """
    vocabulary = tuple(vocabulary)
    builtin = vocabulary == LABELS
    matcher, word_re = (_synonym_matcher, _WORD) if builtin else (_name_matcher(vocabulary), _NAME_WORD)
    seq: list[str] = []
    for sentence in re.split(r"[;!?\n]+|\.(?=\s|$)" if not builtin else r"[.;!?\n]+", text.lower()):
        seq.extend(_parse_sentence(word_re.findall(sentence), matcher))
    if not seq:
        hint = (f"use words such as {', '.join(LABELS)}, rotate, bend, yank, shift, sway" if builtin
                else f"name the primitives: {', '.join(vocabulary)}")
        raise PicksegError(None, f"instruction {text!r} names no primitive ({hint})")
    return seq


def _parse_sentence(words: list[str], matcher: Matcher = _synonym_matcher) -> list[str]:
    found: list[tuple[int, int, str]] = []  # (first word, word after the name, label)
    skip_to = 0
    for i, w in enumerate(words):
        if i < skip_to:
            continue
        hit = matcher(words, i)
        if hit is not None:
            skip_to = i + hit[1]
            if w == "sideways" and found and matcher is _synonym_matcher:
                continue  # "move it sideways" after a verb already counted
            found.append((i, skip_to, hit[0]))
        elif w in _REPEAT and found:
            found.extend([found[-1]] * (_REPEAT[w] - 1))
        elif w == "times" and i > 0 and words[i - 1] in ("two", "three") and found:
            found.extend([found[-1]] * ({"two": 2, "three": 3}[words[i - 1]] - 1))
    labels = [lab for _, _, lab in found]
    if len(found) == 2:
        (first, first_end, _), (second, _, _) = found
        # "A after B" → B, A ; "before B, A" → A, B
        between = words[first_end:second]
        if "after" in between and "then" not in between:
            labels.reverse()
        elif "before" in words[:first] and "then" not in between:
            labels.reverse()
    return labels
