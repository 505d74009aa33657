"""How a file becomes a :class:`~pickseg.types.Motion`: the options every command shares.

One frozen :class:`InputOptions` is made once (from the command line by
:func:`pickseg.cli.common.input_options`, or by the page's server) and passed whole to
:func:`pickseg.io.load_motion`, so no call site can forget one of them. A new input option is
one new field here (with its default), one flag in ``cli/common.py:add_input_args`` whose
``dest`` is the field's name, and its use in :func:`pickseg.io.load_motion`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from ..preprocess import DEFAULT_RATE_HZ, DEFAULT_SIGMA_S


@dataclass(frozen=True)
class InputOptions:
    """How a recording becomes a velocity series.

    input: ``auto``, ``pose`` or ``velocity`` (see :func:`pickseg.io.load_motion`).
    rate_hz: the processed sample rate (the paper's 20 Hz).
    sigma_s: the Gaussian kernel width in seconds (the authors' 0.1 s).
    frame: a frame spec re-expressing base-frame poses in {F}, or None.
    topic: a ROS bag's pose topic (None: the bag's only one).
    frames: ``"PARENT,CHILD"``, the transform to read from a tf topic.
    """

    input: str = "auto"
    rate_hz: float = DEFAULT_RATE_HZ
    sigma_s: float = DEFAULT_SIGMA_S
    frame: str | None = None
    topic: str | None = None
    frames: str | None = None

    @classmethod
    def from_mapping(cls, values) -> "InputOptions":
        """The options named in ``values`` (a dict or an object's attributes); the rest default."""
        get = values.get if isinstance(values, dict) else (lambda k, d: getattr(values, k, d))
        missing = object()
        picked = {f.name: v for f in fields(cls) if (v := get(f.name, missing)) is not missing}
        return cls(**picked)

    def to_dict(self) -> dict:
        """JSON-ready form, for reports and the prediction cache's fingerprint."""
        return {k: (None if v is None else v if isinstance(v, (int, float)) else str(v))
                for k, v in asdict(self).items()}
