"""A recording plainly not in {F} gets one warning that says how to fix it."""

from __future__ import annotations

import numpy as np
import pytest

from pickseg.io import load_motion
from pickseg.preprocess.quaternion import from_axis_angle, qmul
from pickseg.synth import generate
from pickseg.synth.dataset import write_demo
from pickseg.types import Recording


BASE_Q = from_axis_angle(np.array([0.0, 0.0, 1.0]), np.array(np.pi / 2))  # {F} seen from the base
BASE_ORIGIN = np.array([0.45, -0.25, 0.30])


def _in_base_frame(rec: Recording) -> Recording:
    """The same demonstration as a UR logger writes it: tool 0.5 m from the base, pointing down."""
    from pickseg.preprocess.quaternion import to_matrix

    R = to_matrix(BASE_Q)
    p = rec.p @ R.T + BASE_ORIGIN
    q = qmul(np.broadcast_to(BASE_Q, rec.q.shape), rec.q)
    return Recording(rec.t, p, q)


@pytest.fixture
def recordings(tmp_path):
    rec, truth = generate(["twist", "pull"], 3)
    write_demo(tmp_path / "fruit.mat", rec, truth, "mat")
    write_demo(tmp_path / "base.mat", _in_base_frame(rec), truth, "mat")
    return tmp_path


def test_base_frame_recording_is_told_apart(recordings):
    advice = load_motion(recordings / "base.mat").advice
    assert len(advice) == 1 and "`frame=initial`" in advice[0] and "base frame" in advice[0]
    from pickseg.cli.common import cli_text

    assert "(--frame px,py,pz,qw,qx,qy,qz or --frame FILE.json), or --frame initial if" in cli_text(advice[0])
    assert load_motion(recordings / "fruit.mat").advice == []
    for frame in ("initial", "fruit"):  # the user said which frame: nothing to advise
        assert load_motion(recordings / "base.mat", frame=frame).advice == []


def test_the_cli_warns_once_and_the_fix_works(recordings, capsys):
    from pickseg.cli import main

    assert main(["segment", str(recordings / "base.mat"), "--method", "rules"]) == 0
    wrong = capsys.readouterr()
    assert wrong.err.count("look logged in the robot's base frame") == 1 and "--frame" in wrong.err
    spec = ",".join(f"{v:.12g}" for v in [*BASE_ORIGIN, *BASE_Q])  # {F}'s pose in the base frame
    assert main(["segment", str(recordings / "base.mat"), "--method", "rules", "--frame", spec]) == 0
    fixed = capsys.readouterr()
    assert "base frame" not in fixed.err
    assert main(["segment", str(recordings / "fruit.mat"), "--method", "rules"]) == 0
    right = capsys.readouterr().out
    assert fixed.out == right != wrong.out  # x and y swapped: wrong in the base frame, right in {F}
