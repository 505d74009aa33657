"""pickseg: classify and segment fruit-picking demonstrations into primitive actions.

The library path a notebook follows::

    from pickseg.io import load_recording
    from pickseg.preprocess import preprocess
    from pickseg.segmenters import get_segmenter

    motion = preprocess(load_recording("demo.mat"))
    seg = get_segmenter("rules").fit().predict(motion)
    print(seg.to_text())

Nothing heavy is imported here: submodules load on first use.
"""

from .types import LABELS, Motion, Recording, Segment, Segmentation
from .errors import PicksegError

__version__ = "0.1.0"
__all__ = ["LABELS", "Motion", "Recording", "Segment", "Segmentation", "PicksegError", "__version__"]
