"""Movement primitives from segmented demonstrations: one Cartesian DMP per segment.

>>> from pickseg.dmp import DMPSequence
>>> seq = DMPSequence().fit(recording, segmentation)
>>> scaled = seq.reproduce(scales={0: 1.5})  # the first primitive turns/travels 1.5x
"""

from .primitive import DMPParams, Primitive
from .sequence import DMPSequence, PrimitiveError
from .trajectory import Trajectory, resample

__all__ = ["DMPSequence", "DMPParams", "Primitive", "PrimitiveError", "Trajectory", "resample"]
