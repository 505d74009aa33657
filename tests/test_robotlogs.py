"""Robot logs as recordings: ROS 1/2 bags (rosbags) and UR RTDE CSV logs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from _robotlogs import heldout_demo, quat_to_rotvec, write_all_forms, write_pose_topics, write_rtde
from pickseg.cli.common import cli_text
from pickseg.errors import PicksegError
from pickseg.io import find_recordings, load_motion, load_recording
from pickseg.io.rosbag_write import write_pose_bag
from pickseg.io.rtde import rotvec_to_quat
from pickseg.preprocess.quaternion import from_axis_angle
from pickseg.segmenters import get_segmenter

SRC = Path(__file__).resolve().parents[1] / "src"


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(SRC), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "pickseg", *args], capture_output=True, text=True,
                          env=env, cwd=cwd, timeout=120)


@pytest.fixture(scope="module")
def forms(tmp_path_factory):
    folder = tmp_path_factory.mktemp("robotlogs")
    return write_all_forms(folder, heldout_demo())


def _pose(n=600, rate=200.0):
    t = np.arange(n) / rate
    p = np.column_stack([0.05 * t, 0.01 * np.sin(3 * t), np.full(n, 0.4)])
    q = from_axis_angle(np.array([0.2, -0.4, 0.9]), 0.8 * t + 0.3)
    return t, p, q


# --- every form reads the same poses ----------------------------------------------------------


@pytest.mark.parametrize("kind", ["sqlite3", "mcap", "mcap_file", "sqlite3_file", "ros1", "rtde_comma", "rtde_space"])
def test_every_robot_log_holds_the_mat_poses(forms, kind):
    ref = load_recording(forms["mat"])
    path = forms[kind.removesuffix("_file")]
    if kind.endswith("_file"):  # the storage file on its own, without metadata.yaml beside it
        path = next(p for p in path.iterdir() if p.suffix in (".db3", ".mcap"))
    rec = load_recording(path)
    assert len(rec) == len(ref)
    assert np.allclose(rec.t, ref.t, atol=1e-6)
    assert np.allclose(rec.p, ref.p, atol=1e-9)
    # same rotations (sign-continuous both, so the same sign too)
    assert np.allclose(np.abs(np.sum(rec.q * ref.q, axis=1)), 1.0, atol=1e-9)


def test_every_robot_log_segments_as_its_mat_does_without_topic(forms):
    seg = get_segmenter("examples").fit([])
    ref = seg.predict(load_motion(forms["mat"]))
    assert len(ref.segments) >= 2
    for kind in ("sqlite3", "mcap", "ros1", "rtde_comma", "rtde_space"):
        got = seg.predict(load_motion(forms[kind]))
        assert got.labels == ref.labels, kind
        assert got.n_samples == ref.n_samples, kind
        for a, b in zip(got.segments, ref.segments):
            assert abs(a.start - b.start) <= 1, kind


def test_segment_command_reads_a_bag_folder_and_a_ros1_bag(forms, tmp_path):
    mat = run_cli("segment", str(forms["mat"]), "--method", "rules", "--format", "json")
    assert mat.returncode == 0, mat.stderr
    want = json.loads(mat.stdout)
    res = run_cli("segment", str(forms["sqlite3"]), str(forms["ros1"]), "--method", "rules", "--format", "json")
    assert res.returncode == 0, res.stderr
    docs = [json.loads(line) for line in res.stdout.splitlines()]
    assert [d["recording"] for d in docs] == [forms["sqlite3"].name, forms["ros1"].name]
    for doc in docs:
        assert [s["label"] for s in doc["segments"]] == [s["label"] for s in want["segments"]]
        assert all(abs(a["start"] - b["start"]) <= 1 for a, b in zip(doc["segments"], want["segments"]))


def test_a_folder_lists_bags_and_bag_folders_as_recordings(forms):
    found = find_recordings(forms["mat"].parent)
    names = {p.name for p in found}
    assert {"demo.mat", "demo.bag", "demo_ros2", "demo_mcap", "demo_rtde.csv", "demo_record.csv"} <= names
    # the storage file inside a bag folder is part of that bag, not a recording of its own
    assert not any(p.parent.name in ("demo_ros2", "demo_mcap") for p in found)


# --- topics and frames -------------------------------------------------------------------------


def test_topic_is_found_by_itself_beside_unrelated_topics(tmp_path):
    t, p, q = _pose()
    bag = write_pose_bag(tmp_path / "b.bag", t, p, q, storage="ros1", topic="/tcp_pose",
                         extra={"/diagnostics": ["ok"], "/note": ["x", "y"]})
    rec = load_recording(bag)
    assert np.allclose(rec.p, p)


def test_several_pose_topics_need_topic_and_the_error_lists_them(tmp_path):
    t, p, q = _pose()
    path = write_pose_topics(tmp_path / "two", t, {"/left": (p, q), "/right": (p + [1.0, 0.0, 0.0], q)})
    with pytest.raises(PicksegError) as err:
        load_recording(path)
    assert "2 pose topics" in err.value.message and "/left" in err.value.message and "/right" in err.value.message
    assert "`topic`" in err.value.message and "--topic" in cli_text(err.value.message)  # the CLI's flag
    right = load_recording(path, topic="/right")
    assert np.allclose(right.p[:, 0], p[:, 0] + 1)
    assert np.allclose(load_recording(path, topic="left").p, p)  # the leading slash may be left out
    res = run_cli("preprocess", str(path), "--topic", "/right", "-o", str(tmp_path / "v.csv"))
    assert res.returncode == 0, res.stderr
    res = run_cli("preprocess", str(path), "-o", str(tmp_path / "v2.csv"))
    assert res.returncode == 2 and res.stderr.count("\n") == 1 and "/left" in res.stderr
    assert not (tmp_path / "v2.csv").exists()


@pytest.mark.parametrize("storage", ["sqlite3", "ros1"])
def test_tf_messages_with_frames(tmp_path, storage):
    t, p, q = _pose()
    bag = write_pose_bag(tmp_path / ("tf.bag" if storage == "ros1" else "tf"), t, p, q, storage=storage,
                         topic="/tf", message="TFMessage", frame_id="/base_link", child_frame_id="tool0")
    with pytest.raises(PicksegError, match="`frames=PARENT,CHILD`") as err:
        load_recording(bag)
    assert "--frames PARENT,CHILD" in cli_text(err.value.message)
    rec = load_recording(bag, frames="base_link,tool0")
    assert np.allclose(rec.p, p) and np.allclose(np.abs(np.sum(rec.q * q, axis=1)), 1.0)
    with pytest.raises(PicksegError, match="swap them"):
        load_recording(bag, frames="tool0,base_link")
    with pytest.raises(PicksegError, match="transforms seen: base_link→tool0"):
        load_recording(bag, frames="world,flange")
    with pytest.raises(PicksegError, match="PARENT,CHILD"):
        load_recording(bag, frames="base_link")
    res = run_cli("segment", str(bag), "--frames", "base_link,tool0", "--method", "rules")
    assert res.returncode == 0, res.stderr


def test_transform_stamped_topic(tmp_path):
    t, p, q = _pose()
    bag = write_pose_bag(tmp_path / "ts.mcap_bag", t, p, q, storage="mcap", topic="/tcp", message="TransformStamped")
    rec = load_recording(bag)
    assert np.allclose(rec.p, p)


# --- bad bags: one line, exit 2 ---------------------------------------------------------------


def _fails(*args) -> str:
    """Run the command line in-process; it must exit 2 with one ``pickseg: error:`` line."""
    import contextlib
    import io

    from pickseg.cli import main

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(list(args))
    text = err.getvalue()
    assert code == 2, text
    assert text.startswith("pickseg: error: ") and text.count("\n") == 1, text
    return text


def test_bad_bags_are_one_line_errors(tmp_path):
    t, p, q = _pose()
    good = write_pose_bag(tmp_path / "good.bag", t, p, q, storage="ros1", extra={"/chatter": ["hi"]})
    raw = good.read_bytes()
    (tmp_path / "cut.bag").write_bytes(raw[: len(raw) // 3])
    (tmp_path / "noise.bag").write_bytes(os.urandom(4000))
    (tmp_path / "noise.mcap").write_bytes(os.urandom(4000))
    (tmp_path / "noise.db3").write_bytes(os.urandom(4000))
    broken = tmp_path / "broken_folder"
    broken.mkdir()
    (broken / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    for name in ("cut.bag", "noise.bag", "noise.mcap", "noise.db3", "broken_folder"):
        msg = _fails("segment", str(tmp_path / name), "--method", "rules")
        assert f"{tmp_path / name}: " in msg and "ROS bag" in msg, msg
    msg = _fails("segment", str(good), "--method", "rules", "--topic", "/nope")
    assert "no topic '/nope'" in msg and "/tcp_pose (PoseStamped" in msg
    msg = _fails("segment", str(good), "--method", "rules", "--topic", "/chatter")
    assert "std_msgs/msg/String, not poses" in msg
    msg = _fails("plot", str(good), "--frames", "a,b", "-o", str(tmp_path / "x.png"))
    assert "PoseStamped" in msg
    assert not (tmp_path / "x.png").exists()


def test_empty_topic_and_plain_folder(tmp_path):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.LATEST)
    with Writer(tmp_path / "empty", version=Writer.VERSION_LATEST) as w:
        w.add_connection("/tcp_pose", "geometry_msgs/msg/PoseStamped", typestore=store)
    msg = _fails("segment", str(tmp_path / "empty"), "--method", "rules")
    assert "topic /tcp_pose has no messages" in msg
    (tmp_path / "plain").mkdir()
    with pytest.raises(PicksegError, match="not a recording"):
        load_recording(tmp_path / "plain")


# --- UR RTDE logs ------------------------------------------------------------------------------


def test_rotation_vectors_become_quaternions():
    axis = np.array([0.3, -0.2, 0.93]) / np.linalg.norm([0.3, -0.2, 0.93])
    angles = np.array([0.0, 1e-10, 0.5, 2.0, np.pi - 1e-6, 3.0])
    q = rotvec_to_quat(angles[:, None] * axis)
    assert np.allclose(q, from_axis_angle(axis, angles), atol=1e-12)
    assert np.allclose(quat_to_rotvec(q), angles[:, None] * axis, atol=1e-9)


def test_rtde_axis_flip_at_pi_is_one_rotation(tmp_path):
    # the rotation vector jumps from ~ +π·a to ~ −π·a as the angle passes π: the same rotation
    t = np.arange(400) / 100.0
    angle = np.pi + 0.3 * (t - 2.0)
    q = from_axis_angle(np.array([0.0, 0.0, 1.0]), angle)
    p = np.zeros((len(t), 3))
    path = write_rtde(tmp_path / "flip.csv", t, p, q, "space")
    rec = load_recording(path)
    assert np.allclose(np.abs(np.sum(rec.q * q, axis=1)), 1.0, atol=1e-9)
    assert np.all(np.sum(rec.q[1:] * rec.q[:-1], axis=1) > 0.99)  # continuous through π


def test_rtde_missing_column_is_named(tmp_path):
    path = tmp_path / "short.csv"
    path.write_text("timestamp,actual_TCP_pose_0,actual_TCP_pose_1\n0,0,0\n0.01,0,0\n")
    msg = _fails("segment", str(path), "--method", "rules")
    assert "actual_tcp_pose_2" in msg and "UR RTDE" in msg


def test_the_page_lists_and_loads_bags(forms):
    from pickseg.web.paths import Root
    from pickseg.web.workspace import Workspace

    ws = Workspace(Root(forms["mat"].parent))
    rows = {r["name"]: r for r in ws.recordings()}
    assert {"demo.mat", "demo.bag", "demo_ros2", "demo_mcap", "demo_rtde.csv"} <= set(rows)
    assert not any(name.endswith((".db3", ".mcap")) for name in rows)  # inside their bag folders
    ref = ws.recording(rows["demo.mat"]["path"])
    for name in ("demo_ros2", "demo.bag", "demo_record.csv"):
        got = ws.recording(rows[name]["path"])
        assert got["n_samples"] == ref["n_samples"]
        assert np.allclose(got["channels"]["w_1"], ref["channels"]["w_1"], atol=1e-3)


def test_a_long_bag_streams_into_arrays(tmp_path):
    """Memory grows by the arrays' bytes per message, not by a message object's (~1 kB) each."""
    import tracemalloc

    from pickseg.io.rosbag import load_rosbag

    peaks = {}
    for n in (3000, 15000):
        t = np.arange(n) / 500.0
        p = np.column_stack([0.01 * np.sin(t), 0.01 * np.cos(t), 0.001 * t])
        q = from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.1 * t)
        bag = write_pose_bag(tmp_path / f"long{n}", t, p, q, storage="mcap")
        tracemalloc.start()
        rec = load_rosbag(bag)
        peaks[n] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert len(rec) == n
    per_message = (peaks[15000] - peaks[3000]) / 12000
    assert per_message < 400, f"{per_message:.0f} bytes per message"


def test_evaluate_scores_a_folder_of_bags(forms, tmp_path):
    import shutil

    test = tmp_path / "ds" / "test"
    test.mkdir(parents=True)
    labels = forms["mat"].with_name("demo.labels.json").read_text()
    shutil.copytree(forms["sqlite3"], test / "run1")
    shutil.copy(forms["ros1"], test / "run2.bag")
    shutil.copy(forms["rtde_space"], test / "run3.csv")
    for name in ("run1", "run2", "run3"):
        (test / f"{name}.labels.json").write_text(labels)
    import contextlib
    import io

    from pickseg.cli import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        code = main(["evaluate", str(tmp_path / "ds"), "--method", "rules", "--no-plots", "--no-progress"])
    assert code == 0
    metrics = json.loads((tmp_path / "ds" / "eval" / "metrics.json").read_text())
    text = json.dumps(metrics)
    assert all(name in text for name in ("run1", "run2", "run3"))
    assert "rules: 9 / 9" in out.getvalue()


@pytest.mark.parametrize("storage", ["sqlite3", "mcap", "ros1"])
def test_compressed_bags(tmp_path, storage):
    t, p, q = _pose()
    bag = write_pose_bag(tmp_path / ("c.bag" if storage == "ros1" else "c"), t, p, q, storage=storage, compress=True)
    rec = load_recording(bag)
    assert np.allclose(rec.p, p) and np.allclose(np.abs(np.sum(rec.q * q, axis=1)), 1.0)


def test_a_humble_sqlite_bag_without_message_definitions(tmp_path):
    """ROS 2 before Iron stores no message definitions in the .db3: the built-in types read it."""
    import sqlite3

    t, p, q = _pose()
    bag = write_pose_bag(tmp_path / "humble", t, p, q)
    con = sqlite3.connect(bag / "humble.db3")
    con.execute("DROP TABLE message_definitions")
    con.execute("UPDATE schema SET schema_version = 3")
    con.commit()
    con.close()
    rec = load_recording(bag)
    assert np.allclose(rec.p, p)


def test_a_tf_chain_is_composed_with_tf_static(tmp_path):
    """world →(static) base_link → link1 → tool0, beside a camera frame: tool0 in world."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    from pickseg.preprocess.quaternion import qmul, to_matrix

    t, p, q = _pose(n=500)
    store = get_typestore(Stores.LATEST)
    T = store.types
    static = np.r_[0.5, -0.2, 0.1, from_axis_angle(np.array([0.0, 0.0, 1.0]), 0.6)]  # world → base_link
    tool = np.array([0.0, 0.0, 0.12, 1.0, 0.0, 0.0, 0.0])  # link1 → tool0: a fixed offset sent on /tf

    def tr(ns, parent, child, pose):
        stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
        return T["geometry_msgs/msg/TransformStamped"](
            header=T["std_msgs/msg/Header"](stamp=stamp, frame_id=parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=pose[0], y=pose[1], z=pose[2]),
                rotation=T["geometry_msgs/msg/Quaternion"](w=pose[3], x=pose[4], y=pose[5], z=pose[6])))

    tfm = "tf2_msgs/msg/TFMessage"
    with Writer(tmp_path / "chain", version=Writer.VERSION_LATEST) as w:
        c_static = w.add_connection("/tf_static", tfm, typestore=store)
        c_tf = w.add_connection("/tf", tfm, typestore=store)
        t0 = 10**18
        w.write(c_static, t0, store.serialize_cdr(T[tfm](transforms=[tr(t0, "world", "base_link", static)]), tfm))
        for i, ti in enumerate(t):
            ns = t0 + int(round(ti * 1e9))
            moving = [tr(ns, "base_link", "link1", np.r_[p[i], q[i]]), tr(ns, "link1", "tool0", tool),
                      tr(ns, "base_link", "camera", np.r_[0.0, 0.3, 0.5, 1.0, 0.0, 0.0, 0.0])]
            w.write(c_tf, ns, store.serialize_cdr(T[tfm](transforms=moving), tfm))
    rec = load_recording(tmp_path / "chain", frames="world,tool0")
    R0 = to_matrix(static[3:])
    want_p = static[:3] + (R0 @ (p + np.einsum("nij,j->ni", to_matrix(q), tool[:3])).T).T
    want_q = qmul(np.broadcast_to(static[3:], q.shape), q)
    assert len(rec) == len(t)
    assert np.allclose(rec.p, want_p, atol=1e-9)
    assert np.allclose(np.abs(np.sum(rec.q * want_q, axis=1)), 1.0, atol=1e-9)
    direct = load_recording(tmp_path / "chain", frames="base_link,link1")
    assert np.allclose(direct.p, p)
    with pytest.raises(PicksegError, match="never changes"):
        load_recording(tmp_path / "chain", frames="world,base_link")
    with pytest.raises(PicksegError, match="swap them"):
        load_recording(tmp_path / "chain", frames="tool0,world")
    with pytest.raises(PicksegError, match="no transform from camera to tool0"):
        load_recording(tmp_path / "chain", frames="camera,tool0")


def test_evaluate_and_the_page_take_the_topic(forms, tmp_path):
    """The topic travels with the input options to every recording evaluate and the page read."""
    import contextlib
    import io

    from pickseg.cli import main
    from pickseg.io import InputOptions
    from pickseg.web.paths import Root
    from pickseg.web.workspace import Workspace

    ref = load_recording(forms["mat"])
    still = (np.tile(ref.p[:1], (len(ref), 1)), np.tile(ref.q[:1], (len(ref), 1)))
    test = tmp_path / "ds" / "test"
    test.mkdir(parents=True)
    write_pose_topics(test / "run", ref.t, {"/camera_pose": still, "/tcp_pose": (ref.p, ref.q)})
    (test / "run.labels.json").write_text(forms["mat"].with_name("demo.labels.json").read_text())

    def evaluate(*extra):
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            code = main(["evaluate", str(tmp_path / "ds"), "--method", "rules", "--no-plots", "--force", *extra])
        return code, out.getvalue()

    code, _ = evaluate()
    assert code == 2  # two pose topics: the recording fails, and says which
    code, out = evaluate("--topic", "/tcp_pose")
    assert code == 0 and "rules: 3 / 3" in out
    ws = Workspace(Root(test), options=InputOptions(topic="/tcp_pose"))
    (row,) = ws.recordings()
    assert ws.recording(row["path"])["n_samples"] == len(load_motion(forms["mat"]))
