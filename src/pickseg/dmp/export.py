"""What ``pickseg dmp`` writes: the primitives as JSON and the reproduction as a recording CSV."""

from __future__ import annotations

import io

import numpy as np

from .trajectory import Trajectory

CSV_HEADER = "t,px,py,pz,qw,qx,qy,qz"


def trajectory_csv_text(traj: Trajectory) -> str:
    """A recording CSV in pickseg's input layout (docs/formats.md, Inputs), at the grid's rate."""
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([traj.t, traj.p, traj.q]), delimiter=",", fmt="%.9f",
               header=CSV_HEADER, comments="")
    return buf.getvalue()


def dmp_document(sequence, recording: str, source: dict, scales: dict[int, float],
                 goals: dict[int, np.ndarray], provenance: dict, files: dict[str, str]) -> dict:
    """The DMPs JSON: per primitive its label, times, start/goal, weights, parameters, errors."""
    doc = {"recording": recording, "segmentation": source, **sequence.to_dict()}
    for i, prim in enumerate(doc["primitives"]):
        prim["scale"] = scales.get(i, 1.0)
        if i in goals:
            prim["new_goal"] = [round(float(v), 9) for v in goals[i]]
    doc["files"] = files
    doc["provenance"] = provenance
    return doc
