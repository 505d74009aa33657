"""The paper's approaches A, B, C and feedback on a language model (``--method llm``).

- :mod:`.backends`: ``openai:MODEL`` (any OpenAI-compatible server) and ``local`` (llama.cpp).
- :mod:`.encoding`: the series as text, ``raw`` (the paper's table) or ``summary`` (ours).
- :mod:`.prompt`: messages per approach from editable templates, fitted to the context window.
- :mod:`.parse` / :mod:`.repair`: the answer read and made a contiguous segmentation.
- :mod:`.log`: every call in SQLite; identical requests are answered from it.
- :mod:`.protocol`: the paper's feedback experiment (five validation sequences).
"""

from .prompt import APPROACHES
from .segmenter import LLMResult, LLMSegmenter

__all__ = ["LLMSegmenter", "LLMResult", "APPROACHES"]
