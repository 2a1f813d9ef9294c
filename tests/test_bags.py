"""ROS 2 bags as logs (issue 23, item 7): written with rosbags' own Writer from a CSV log, read back the same.

A short synthetic log of the Earth arm (its commands 5 ms late) is written as a CSV and as bags
(MCAP and sqlite3; names as the model's, and with a robot's prefix and a gripper joint the model
lacks; header stamps set, and left at zero so the bag's time stamps count). Each bag must give
the CSV's samples exactly, and ``identify`` the same parameters from the bag as from the CSV.
Every bad bag is one line naming the bag and what was expected.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
from pathlib import Path

import numpy as np
import pytest
from conftest import EXPERIMENTS, cli_stdout

from equiv_bench.cli import main
from equiv_bench.errors import InputError
from equiv_bench.identify.bags import match_joints, write_bag
from equiv_bench.identify.logs import Channel, Log, read_log, write_log
from equiv_bench.identify.synthetic import load_recipe, make_log

EARTH = EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"
PROTOTYPE_PD = EXPERIMENTS / "rigid_arm_prototype_pd.yaml"
JOINTS = ["joint1", "joint2"]
UNKNOWNS = "m2,cv2,delay"


def _ns(c: Channel | None) -> Channel | None:
    """Times on whole nanoseconds, as a bag stores them (so the CSV and the bag hold the same instants)."""
    return None if c is None else Channel(np.round(c.t * 1e9) / 1e9, c.values)


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    recipe = load_recipe(EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml")
    syn = make_log(recipe.model_copy(update={"duration": "2 s", "delay": "5 ms"}))
    log = dataclasses.replace(syn.log, q=_ns(syn.log.q), qd=_ns(syn.log.qd), tau=_ns(syn.log.tau))
    d = tmp_path_factory.mktemp("bags")
    out = {"csv": write_log(d / "log.csv", log)}
    out["mcap"] = write_bag(d / "mcap_bag", log, JOINTS)
    out["sqlite3"] = write_bag(d / "sqlite_bag", log, ["panda_joint1", "panda_joint2"], storage="sqlite3", header_stamps=False,
                               extra_joints=["panda_finger_joint1", "panda_finger_joint2"])  # fmt: skip
    out["mcap_file"] = next(out["mcap"].glob("*.mcap"))
    out["db3_file"] = next(out["sqlite3"].glob("*.db3"))
    return out


@pytest.mark.parametrize("bag", ["mcap", "sqlite3", "mcap_file", "db3_file"])
def test_a_bag_gives_the_csv_log(logs: dict[str, Path], bag: str) -> None:
    csv, got = read_log(logs["csv"], 2, JOINTS), read_log(logs[bag], 2, JOINTS)
    for sig in ("q", "qd", "tau"):
        a, b = getattr(csv, sig), getattr(got, sig)
        assert np.array_equal(a.t, b.t) and np.array_equal(a.values, b.values), sig
    meta = got.meta["bag"]
    assert meta["topic"] == "/joint_states" and len(csv.q.t) > 900 and len(csv.tau.t) > 1800
    if bag in ("sqlite3", "db3_file"):  # a robot's prefix, a gripper the model lacks, stamps left at zero
        assert meta["joints"] == {"joint1": "panda_joint1", "joint2": "panda_joint2"}
        assert meta["ignored_joints"] == ["panda_finger_joint1", "panda_finger_joint2"] and meta["time_from"] == "bag time stamp"
        assert any("ignored: panda_finger_joint1, panda_finger_joint2" in c for c in got.comments)
    else:
        assert meta["ignored_joints"] == [] and meta["time_from"] == "header.stamp"


@pytest.fixture(scope="module")
def identified(logs: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, list[str], list[str]]:
    """``identify`` of the CSV with ``--experiment`` (JSON, stderr's warnings), and the arguments for the bag."""
    base = ["identify", str(EARTH), "--unknowns", UNKNOWNS, "--results", str(tmp_path_factory.mktemp("results")), "--json", "--no-progress"]
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc, out = cli_stdout([*base[:2], str(logs["csv"]), *base[2:], "--experiment", str(PROTOTYPE_PD)])
    assert rc == 0
    return json.loads(out), [line for line in err.getvalue().splitlines() if line.startswith("WARNING")], base


def test_identify_gives_the_same_parameters_from_the_bag(logs: dict[str, Path], identified: tuple[dict, list[str], list[str]],
                                                         capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    csv, _, base = identified
    rc, out = cli_stdout([*base[:2], str(logs["sqlite3"]), *base[2:], "--topic", "/joint_states"])
    assert rc == 0
    bag = json.loads(out)
    assert "(not in the model, or held) ignored: panda_finger_joint1, panda_finger_joint2" in capsys.readouterr().err
    a = {p["parameter"]: p for p in csv["parameters"]}
    b = {p["parameter"]: p for p in bag["parameters"]}
    assert set(a) == set(UNKNOWNS.split(","))
    for name in a:
        assert b[name]["identified"] == pytest.approx(a[name]["identified"], rel=1e-9, abs=1e-12), name
        assert b[name]["interval"] == pytest.approx(a[name]["interval"], rel=1e-6), name
    assert a["delay"]["identified"] > 0.004  # the 5 ms delay seen


def test_identify_and_predict_report_the_unstable_loop(identified: tuple[dict, list[str], list[str]], tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:  # fmt: skip
    """The identified delay (4.4 ms of a true 5 ms here) makes the experiment's PD loop unstable (issue 23, item 5):
    identify --experiment and predict say so in one line each side, and in their JSON."""
    csv, warned, _ = identified
    stability = csv["flight"]["stability"]
    assert stability["prototype"]["status"] == "unstable" and stability["prototype"]["spectral_radius"] > 1
    assert stability["prototype"]["delay_s"] == csv["flight"]["compensation"]["delay_s"] > 0.004  # the check ran with it
    assert len(warned) == 2 and "UNSTABLE" in warned[0] and "earth_arm" in warned[0] and "moon_arm" in warned[1]
    recipe = load_recipe(EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_pd_run.yaml")
    run_log = write_log(tmp_path / "run.csv", make_log(recipe.model_copy(update={"delay": "5 ms", "substeps": 1})).log)
    rc, out = cli_stdout(["predict", str(PROTOTYPE_PD), str(run_log), "--identified", csv["run_dir"], "--samples", "1",
                    "--results", str(tmp_path / "results"), "--json", "--no-progress"])  # fmt: skip
    assert rc == 0
    pred = json.loads(out)
    assert pred["stability"]["prototype"]["status"] == "unstable"
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("WARNING")]
    assert len(warned) == 2 and warned[0].startswith("WARNING: earth_arm") and "UNSTABLE" in warned[0]


def _bad_bags(tmp_path: Path, log: Log) -> dict[str, tuple[Path, list[str], str]]:
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    wrong = tmp_path / "string_bag"
    with Writer(wrong, version=9) as w:
        c = w.add_connection("/joint_states", "std_msgs/msg/String", typestore=store)
        w.write(c, 1, store.serialize_cdr(store.types["std_msgs/msg/String"](data="hello"), "std_msgs/msg/String"))
    empty = tmp_path / "empty_bag"
    with Writer(empty, version=9) as w:
        w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
    short = dataclasses.replace(log, q=Channel(log.q.t[:50], log.q.values[:50]), tau=Channel(log.tau.t[:50], log.tau.values[:50]), qd=None)
    one_joint = write_bag(tmp_path / "one_joint", dataclasses.replace(short, q=Channel(short.q.t, short.q.values[:, :1]),
                          tau=Channel(short.tau.t, short.tau.values[:, :1])), ["joint1"])  # fmt: skip
    named = write_bag(tmp_path / "other_topic", short, JOINTS, topic="/arm/joint_states")
    return {
        "no such topic": (named, [], "a topic of the bag (--topic): /arm/joint_states (sensor_msgs/msg/JointState)"),
        "wrong message type": (wrong, [], "got 'std_msgs/msg/String'; expected sensor_msgs/msg/JointState messages"),
        "empty bag": (empty, [], "'0 messages'"),
        "a joint missing": (one_joint, [], "missing: joint2"),
        "not a bag": (tmp_path / "nothing.mcap", [], "an existing bag"),
    }


@pytest.mark.parametrize("case", ["no such topic", "wrong message type", "empty bag", "a joint missing", "not a bag"])
def test_a_bad_bag_is_one_error_line(logs: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str) -> None:
    path, extra, expected = _bad_bags(tmp_path, read_log(logs["csv"], 2, JOINTS))[case]
    rc = main(["identify", str(EARTH), str(path), "--results", str(tmp_path / "results"), "--no-progress", *extra])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert str(path) in err and expected in err, err
    assert not (tmp_path / "results").exists() or not any((tmp_path / "results").rglob("identification.json"))


def test_another_device_s_messages_on_the_topic_are_skipped(tmp_path: Path) -> None:
    """A gripper publishing its own JointState on the same topic: its messages are skipped and counted."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    JointState, Header, Time = (
        store.types[k] for k in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header", "builtin_interfaces/msg/Time")
    )
    path = tmp_path / "two_devices"
    with Writer(path, version=9) as w:
        c = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=store)
        for k in range(10):
            for names, v in ((["fr3_joint1", "fr3_joint2"], [0.1 * k, -0.1 * k]), (["fr3_finger_joint1"], [0.04])):
                ns = 1_000_000 * k + (0 if len(names) == 2 else 500_000)
                msg = JointState(header=Header(stamp=Time(sec=5, nanosec=ns), frame_id=""), name=names, position=np.array(v),
                                 velocity=np.zeros(0), effort=np.array(v) * 10)  # fmt: skip
                w.write(c, 5_000_000_000 + ns, store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
    log = read_log(path, 2, JOINTS)
    assert log.meta["bag"]["messages_skipped"] == 10 and log.meta["bag"]["ignored_joints"] == ["fr3_finger_joint1"]
    assert np.allclose(log.q.t, np.arange(10) * 1e-3) and np.allclose(log.tau.values[:, 1], -np.arange(10)) and log.qd is None


def test_joint_names_match_with_a_prefix_on_either_side() -> None:
    assert match_joints(["panda_joint1", "panda_joint2", "panda_finger_joint1"], JOINTS, "bag", "/t") == ([0, 1], ["panda_finger_joint1"])
    assert match_joints(["joint2", "joint1"], ["ur5e/joint1", "ur5e/joint2"], "bag", "/t") == ([1, 0], [])
    assert match_joints(["joint1", "panda_joint1", "joint2"], JOINTS, "bag", "/t") == ([0, 2], ["panda_joint1"])  # exact names first
    with pytest.raises(InputError, match="missing: joint2"):
        match_joints(["panda_joint1", "panda_finger_joint2"], JOINTS, "bag", "/t")
