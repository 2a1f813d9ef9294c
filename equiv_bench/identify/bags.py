"""ROS 2 bags as logs: ``sensor_msgs/msg/JointState`` on a topic, read without a ROS install.

A robot running ROS 2 records its joints as ``sensor_msgs/msg/JointState`` messages (by
``ros2 bag record /joint_states``) into a *bag*: a folder with ``metadata.yaml`` and its storage
files (MCAP, the default since ROS 2 Iron, or sqlite3 ``.db3``), or one such file on its own.
:func:`read_bag` makes one the same :class:`~equiv_bench.identify.logs.Log` a CSV log gives
(read with the ``rosbags`` library, pure Python):

- ``position`` -> the angles ``q`` (rad), ``velocity`` -> ``qd`` (rad/s), ``effort`` -> the torque
  channel ``tau`` (N m; the measured joint torques of a robot with torque sensors, or the
  commanded ones, as its driver publishes them). A field left empty in a message (ROS's way of
  saying "not available"), or all NaN, is not sampled at that instant, as an empty CSV cell.
- Each message's time is its ``header.stamp`` (when the driver sampled the joints), or, where a
  driver leaves the stamp at zero, the bag's receive time stamp; times are counted from the
  first message's, in exact integer nanoseconds (``t = (stamp - stamp_0) / 1e9``).
- Joints are matched to the model's by name: the same name, or the same name with a robot's
  prefix on either side (``panda_joint1`` for the model's ``joint1``, or the other way round;
  a prefix ends in ``_``, ``/``, ``:``, ``.`` or ``-``). Joints in the bag but not in the model
  (a gripper's fingers) are ignored, and said so in the log's comments and ``meta``.

Every problem (no such topic, with the topics present; another message type; a joint of the
model missing; a bag with no messages; a field of the wrong length; NaN among values) is one
:class:`~equiv_bench.errors.InputError` naming the bag, the topic and what was expected.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.files import note_input
from equiv_bench.identify.logs import Channel, Log, match_names

#: What ``identify`` and ``predict`` read when ``--topic`` is not given.
DEFAULT_TOPIC = "/joint_states"
JOINT_STATE = "sensor_msgs/msg/JointState"
#: A bag's storage files.
BAG_SUFFIXES = (".mcap", ".db3")
_EXPECTED = "a ROS 2 bag: a folder with metadata.yaml, or its .mcap (MCAP) or .db3 (sqlite3) storage file"
_FIELDS = {"q": "position", "qd": "velocity", "tau": "effort"}


def is_bag(path: str | Path) -> bool:
    """Whether ``path`` names a bag: a ``.mcap`` or ``.db3`` file, or a folder with ``metadata.yaml``
    (or with storage files but no ``metadata.yaml``: :func:`read_bag` then says to name the file)."""
    p = Path(path)
    if p.suffix.lower() in BAG_SUFFIXES:
        return True
    return p.is_dir() and ((p / "metadata.yaml").is_file() or any(f.suffix.lower() in BAG_SUFFIXES for f in p.iterdir()))


def match_joints(bag_names: Sequence[str], model_names: Sequence[str], file: str | Path, topic: str) -> tuple[list[int], list[str]]:
    """``(index in bag_names of each model joint, the bag's names no model joint took)``, matched as a CSV's
    named columns are (:func:`~equiv_bench.identify.logs.match_names`); one error naming the missing ones."""
    found = match_names(bag_names, model_names)
    if all(k is not None for k in found):
        taken = set(found)
        return [int(k) for k in found if k is not None], [b for k, b in enumerate(bag_names) if k not in taken]
    missing = [m for m, k in zip(model_names, found, strict=True) if k is None]
    raise InputError(
        file, f"topic {topic}: JointState.name", list(bag_names),
        f"every joint of the model ({', '.join(model_names)}) by name, or with one prefix such as robot_{model_names[0]} "
        f"for all of them (missing: {', '.join(missing)})",
    )  # fmt: skip


def _open(p: Path) -> Any:
    from rosbags.rosbag2 import Reader

    if p.is_dir() and not (p / "metadata.yaml").is_file():
        files = sorted(f.name for f in p.iterdir() if f.suffix.lower() in BAG_SUFFIXES)
        raise InputError(
            p, "metadata.yaml", None, f"a bag folder with its metadata.yaml, or the storage file itself named ({', '.join(files)})"
        )
    try:
        reader = Reader(p)
        reader.open()
    except FileNotFoundError:
        raise InputError(p, "<file>", str(p), f"an existing bag ({_EXPECTED})") from None
    except Exception as exc:  # rosbags' ReaderError, a sqlite or MCAP decoding error: the file is not a readable bag
        raise InputError(p, "<file>", f"{type(exc).__name__}: {exc}", f"a readable bag ({_EXPECTED})") from None
    return reader


def read_bag(path: str | Path, n_joints: int | None = None, joint_names: list[str] | None = None, topic: str | None = None) -> Log:
    """The log a bag's ``JointState`` messages on ``topic`` (default :data:`DEFAULT_TOPIC`) make (module docstring).

    ``joint_names``: the model's joints, in its order (default ``joint1 .. joint<n_joints>``; with
    neither, the bag's own joints in its first message's order)."""
    from rosbags.typesys import Stores, get_typestore

    p = Path(path)
    topic = topic or DEFAULT_TOPIC
    if not p.exists():
        raise InputError(p, "<file>", str(p), f"an existing bag ({_EXPECTED})")
    note_input(p)
    reader = _open(p)
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        if topic not in topics:
            present = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "none: the bag is empty"
            raise InputError(p, "topic", topic, f"a topic of the bag (--topic): {present}")
        connections = [c for c in reader.connections if c.topic == topic]
        odd = sorted({c.msgtype for c in connections if c.msgtype != JOINT_STATE})
        if odd:
            raise InputError(p, f"topic {topic}", ", ".join(odd), f"{JOINT_STATE} messages (the joints' position, velocity, effort)")
        typestore = get_typestore(Stores.ROS2_HUMBLE)
        messages = []
        for k, (conn, bag_ns, raw) in enumerate(reader.messages(connections=connections)):
            try:
                msg = typestore.deserialize_cdr(raw, conn.msgtype)
            except Exception as exc:  # a truncated or foreign message
                raise InputError(p, f"topic {topic}, message {k + 1}", type(exc).__name__, f"a {JOINT_STATE} message in CDR") from None
            messages.append((k, int(bag_ns), msg))
    finally:
        reader.close()
    if not messages:
        raise InputError(p, f"topic {topic}", "0 messages", f"{JOINT_STATE} messages with the joints' position and effort")
    return _log(p, topic, messages, n_joints, joint_names)


def _log(p: Path, topic: str, messages: list[tuple[int, int, Any]], n_joints: int | None, joint_names: list[str] | None) -> Log:
    names = list(joint_names) if joint_names else ([f"joint{j + 1}" for j in range(n_joints)] if n_joints else list(messages[0][2].name))
    stamps, from_header = [], 0
    rows: dict[str, list[tuple[int, np.ndarray]]] = {s: [] for s in _FIELDS}
    ignored: dict[str, None] = {}
    cache: dict[tuple[str, ...], list[int] | None] = {}
    first_error: InputError | None = None
    for key in dict.fromkeys(tuple(msg.name) for _, _, msg in messages):
        try:
            cache[key], extra = match_joints(key, names, p, topic)
            ignored.update(dict.fromkeys(extra))
        except InputError as err:  # another device's joints on the topic (a gripper's own messages), if others have the model's
            cache[key], first_error = None, first_error or err
    if all(v is None for v in cache.values()):
        assert first_error is not None
        raise first_error
    for key, idx in cache.items():
        if idx is None:
            ignored.update(dict.fromkeys(key))
    first = next(k for k, v in cache.items() if v is not None)
    mapping = {m: first[i] for m, i in zip(names, cache[first], strict=True)}  # type: ignore[arg-type]
    skipped = 0
    for k, bag_ns, msg in messages:
        key = tuple(msg.name)
        idx = cache[key]
        if idx is None:
            skipped += 1
            continue
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        from_header += stamp != 0
        ns = stamp if stamp != 0 else bag_ns
        stamps.append(ns)
        for sig, fname in _FIELDS.items():
            values = np.asarray(getattr(msg, fname), dtype=float)
            if values.size == 0:
                continue
            if values.size != len(key):
                raise InputError(p, f"topic {topic}, message {k + 1}: JointState.{fname}", f"{values.size} values",
                                 f"one per name ({len(key)}), or none (not sampled)")  # fmt: skip
            picked = values[idx]
            finite = np.isfinite(picked)
            if not finite.any():
                continue  # a driver's NaN for "not available"
            if not finite.all():
                bad = names[int(np.flatnonzero(~finite)[0])]
                raise InputError(p, f"topic {topic}, message {k + 1}: JointState.{fname}[{bad}]", float(picked[~finite][0]),
                                 "a finite value for every joint of the model (or the whole field empty or NaN: not sampled)")  # fmt: skip
            rows[sig].append((ns, picked))
    if not stamps:
        raise InputError(
            p, f"topic {topic}: JointState.name", list(messages[0][2].name), f"the model's joints ({', '.join(names)}) in some message"
        )
    channels: dict[str, Channel] = {}
    dropped: dict[str, int] = {}
    t0 = min(stamps)
    for sig, fname in _FIELDS.items():
        samples = sorted(rows[sig], key=lambda r: r[0])
        if sig == "qd" and not samples:
            continue
        kept, repeats = _unique(samples, p, topic, fname)
        if len(kept) < 2:
            raise InputError(
                p, f"topic {topic}: JointState.{fname}", f"{len(kept)} samples", f"at least two messages with the joints' {fname}"
            )
        channels[sig] = Channel(np.array([(ns - t0) / 1e9 for ns, _ in kept]), np.vstack([v for _, v in kept]))
        if repeats:
            dropped[sig] = repeats
    used = len(messages) - skipped
    time_from = (
        "header.stamp"
        if from_header == used
        else ("bag time stamp" if from_header == 0 else f"header.stamp ({from_header} messages), else the bag time stamp")
    )
    comments = [
        f"ROS 2 bag {p}, topic {topic}: {len(messages)} {JOINT_STATE} messages; time from {time_from}, counted from the first message's"
    ]
    if ignored:
        comments.append(f"joints in the bag that are not the design's logged joints (not in the model, or held at qpos0), ignored: {', '.join(ignored)}")
    if skipped:
        comments.append(f"messages without any of the model's joints, skipped: {skipped}")
    if dropped:
        comments.append(
            "messages repeating an earlier one's time and values, dropped: " + ", ".join(f"{_FIELDS[s]} {n}" for s, n in dropped.items())
        )
    meta: dict[str, object] = {
        "bag": {"path": str(p), "topic": topic, "messages": used, "messages_skipped": skipped, "time_from": time_from, "start_ns": t0,
                "joints": mapping, "ignored_joints": list(ignored), "duplicates_dropped": dropped},
    }  # fmt: skip
    return Log(str(p), channels["q"], channels["tau"], channels.get("qd"), comments=tuple(comments), meta=meta)


def _unique(samples: list[tuple[int, np.ndarray]], p: Path, topic: str, fname: str) -> tuple[list[tuple[int, np.ndarray]], int]:
    """Samples with increasing times: a repeat of the same time and values (a message recorded twice) is dropped;
    the same time with other values is an error (two readings cannot share an instant)."""
    kept: list[tuple[int, np.ndarray]] = []
    dropped = 0
    for ns, v in samples:
        if kept and kept[-1][0] == ns:
            if np.array_equal(kept[-1][1], v):
                dropped += 1
                continue
            raise InputError(p, f"topic {topic}: JointState.{fname}", f"two messages stamped {ns} ns with different values",
                             "one reading per instant (times must increase)")  # fmt: skip
        kept.append((ns, v))
    return kept, dropped


# ------------------------------------------------------------------ writing (tests, and a CSV log turned into a bag)
def write_bag(
    path: str | Path, log: Log, joint_names: Sequence[str], *, topic: str = DEFAULT_TOPIC, storage: str = "mcap",
    start_ns: int = 1_700_000_000_000_000_000, header_stamps: bool = True, extra_joints: Sequence[str] = (),
) -> Path:  # fmt: skip
    """Write ``log`` as a bag folder of ``JointState`` messages on ``topic`` (``storage``: ``mcap`` or ``sqlite3``).

    One message per instant any signal was sampled, with the fields sampled then (the others
    empty); its header stamp and bag time ``start_ns + round(t 1e9)`` (``header_stamps=False``:
    the stamps left at zero, as some drivers do). ``extra_joints``: more names in every message
    (at 0), e.g. a gripper's, which the model lacks."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    JointState = store.types[JOINT_STATE]
    Header, Time = store.types["std_msgs/msg/Header"], store.types["builtin_interfaces/msg/Time"]
    plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}[storage]
    channels = {s: c for s, c in (("q", log.q), ("qd", log.qd), ("tau", log.tau)) if c is not None}
    at: dict[int, dict[str, np.ndarray]] = {}
    for sig, c in channels.items():
        for t, v in zip(c.t, c.values, strict=True):
            at.setdefault(round(float(t) * 1e9), {})[sig] = v
    names = [*joint_names, *extra_joints]
    pad = np.zeros(len(extra_joints))
    p = Path(path)
    with Writer(p, version=9, storage_plugin=plugin) as writer:
        conn = writer.add_connection(topic, JOINT_STATE, typestore=store)
        for ns in sorted(at):
            stamp = start_ns + ns
            fields = {fname: (np.concatenate([at[ns][sig], pad]) if sig in at[ns] else np.zeros(0)) for sig, fname in _FIELDS.items()}
            sec, nsec = divmod(stamp, 1_000_000_000) if header_stamps else (0, 0)
            msg = JointState(header=Header(stamp=Time(sec=sec, nanosec=nsec), frame_id=""), name=names, **fields)
            writer.write(conn, stamp, store.serialize_cdr(msg, JOINT_STATE))
    return p


def bag_note(log: Log) -> str | None:
    """One line on what a bag's log left out (joints not in the model, repeated messages), or ``None``."""
    bag = log.meta.get("bag") if isinstance(log.meta, dict) else None
    if not isinstance(bag, dict):
        return None
    parts = []
    if bag.get("ignored_joints"):
        parts.append(f"joints that are not the design's logged joints (not in the model, or held) ignored: {', '.join(bag['ignored_joints'])}")
    if bag.get("messages_skipped"):
        parts.append(f"{bag['messages_skipped']} messages without the model's joints skipped")
    if bag.get("duplicates_dropped"):
        parts.append("repeated messages dropped: " + ", ".join(f"{_FIELDS[s]} {n}" for s, n in bag["duplicates_dropped"].items()))
    return f"{log.source} (topic {bag['topic']}): {'; '.join(parts)}" if parts else None
