"""What ``pickseg dmp`` writes: the primitives as JSON and the reproduction as a recording CSV."""

from __future__ import annotations

import io

import numpy as np

from .trajectory import Trajectory, displacement

CSV_HEADER = "t,px,py,pz,qw,qx,qy,qz"


def trajectory_csv_text(traj: Trajectory) -> str:
    """A recording CSV in pickseg's input layout (docs/formats.md, Inputs), at the grid's rate."""
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([traj.t, traj.p, traj.q]), delimiter=",", fmt="%.9f",
               header=CSV_HEADER, comments="")
    return buf.getvalue()


def dmp_document(sequence, recording: str, source: dict, scales: dict[int, float],
                 goals: dict[int, np.ndarray], provenance: dict, files: dict[str, str],
                 changed: Trajectory | None = None) -> dict:
    """The DMPs JSON: per primitive its label, times, start/goal, weights, parameters, errors.

    With ``changed`` (the reproduction after ``scales``/``goals``), each primitive also records
    what the change did to its segment, learned → changed: the largest rotation from its first
    pose (degrees) and the travel from its first to its last position (mm).
    """
    doc = {"recording": recording, "segmentation": source, **sequence.to_dict()}
    for i, (prim, entry) in enumerate(zip(sequence.primitives_, doc["primitives"])):
        entry["scale"] = scales.get(i, 1.0)
        if i in goals:
            entry["new_goal"] = [round(float(v), 9) for v in goals[i]]
        if changed is not None:
            before = displacement(sequence.reproduction_, prim.first, prim.last)
            after = displacement(changed, prim.first, prim.last)
            entry["changed"] = {"turn_deg": [round(before[0], 3), round(after[0], 3)],
                                "travel_mm": [round(before[1], 3), round(after[1], 3)]}
    doc["files"] = files
    doc["provenance"] = provenance
    return doc
