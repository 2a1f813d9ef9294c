"""Trajectory logs of a prototype: what it was commanded and what its encoders read.

A log is a CSV file whose header names every column with its unit, as system files write
values (``equiv_bench.similitude.units``: pint, any unit of the right dimension)::

    # lines starting with '#' are comments
    t [s], q1 [rad], q2 [rad], qd1 [rad/s], qd2 [rad/s], tau1 [N*m], tau2 [N*m]
    0.000, 0.6012, -0.4987, , , 12.5, -3.1
    0.001, , , , , 12.7, -3.0
    0.002, 0.6015, -0.4990, 0.151, -0.102, 12.9, -2.9

- ``t``: time, strictly increasing down the file;
- ``q1 .. qn``: measured joint angles (an angle unit: rad, deg), in the design's joint order; or
  named by joint, ``q_<joint>`` (``q_shoulder_lift [deg]``), with ``qd_<joint>`` and ``tau_<joint>``,
  when the design is an MJCF model whose joints have names;
- ``tau1 .. taun``: the commanded joint torques (a torque unit: N*m), as the controller sent them;
- ``qd1 .. qdn``: measured joint velocities, optional (rad/s, deg/s, rpm).

Signals sampled at different rates share the file: a cell is left empty where that signal was
not sampled at that instant. The joints of one signal are sampled together (all ``q`` cells of
a line are filled, or none). A run folder's own per-system output (``results/<experiment>/<run>/
system2.csv``, beside its ``report.json``), or the run folder itself (its ``trajectories.npz``), is a log too;
so is a ROS 2 bag of ``sensor_msgs/msg/JointState`` (:mod:`equiv_bench.identify.bags`).

Every problem (a missing column, a unit of the wrong dimension, a time that does not increase,
a NaN, text where a number belongs) is one :class:`InputError` naming the file, the column,
the line and what was expected.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.files import note_input
from equiv_bench.similitude.units import DIMENSIONLESS, FREQUENCY, TIME, TORQUE, Dimension, parse_quantity

#: Signal -> (dimension, what its unit must be, SI unit written by :func:`write_log`).
SIGNALS: dict[str, tuple[Dimension, str, str]] = {
    "q": (DIMENSIONLESS, "an angle unit (rad, deg)", "rad"),
    "qd": (FREQUENCY, "an angular-velocity unit (rad/s, deg/s, rpm)", "rad/s"),
    "tau": (TORQUE, "a torque unit (N*m)", "N*m"),
}
_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z_0-9]*)\s*\[(.*)\]\s*$")
_NAME = re.compile(r"^(q|qd|tau)([1-9][0-9]*)$")
RUN_CSV_NAMES = ("system1.csv", "system2.csv")


@dataclass(frozen=True)
class Channel:
    """One signal: its sample times (s) and values (SI), one column per joint."""

    t: np.ndarray  #: (N,)
    values: np.ndarray  #: (N, n)

    @property
    def period(self) -> float:
        """The mean sample period (s)."""
        return float((self.t[-1] - self.t[0]) / (len(self.t) - 1)) if len(self.t) > 1 else math.nan


@dataclass(frozen=True)
class Log:
    """A prototype log: measured angles, commanded torques, optionally measured velocities."""

    source: str
    q: Channel  #: rad
    tau: Channel  #: N m, as commanded
    qd: Channel | None = None  #: rad/s
    comments: tuple[str, ...] = ()
    meta: dict[str, object] = field(default_factory=dict)

    @property
    def n_joints(self) -> int:
        return self.q.values.shape[1]

    @property
    def span(self) -> tuple[float, float]:
        """The time both angles and torques cover."""
        return max(self.q.t[0], self.tau.t[0]), min(self.q.t[-1], self.tau.t[-1])

    def summary(self) -> dict[str, object]:
        out: dict[str, object] = {
            "source": self.source,
            "joints": self.n_joints,
            "q": {"samples": len(self.q.t), "rate_Hz": 1 / self.q.period, "from_s": float(self.q.t[0]), "to_s": float(self.q.t[-1])},
            "tau": {"samples": len(self.tau.t), "rate_Hz": 1 / self.tau.period, "from_s": float(self.tau.t[0]), "to_s": float(self.tau.t[-1])},
        }
        if self.qd is not None:
            out["qd"] = {"samples": len(self.qd.t), "rate_Hz": 1 / self.qd.period}
        return out | ({"meta": self.meta} if self.meta else {})


# ------------------------------------------------------------------ reading
def read_log(path: str | Path, n_joints: int | None = None, joint_names: list[str] | None = None, topic: str | None = None) -> Log:
    """Read a log CSV, a ROS 2 bag, or a run folder's output (``n_joints``: what the system has).

    A bag (a folder with ``metadata.yaml``, or a ``.mcap`` / ``.db3`` file) is read by
    :func:`~equiv_bench.identify.bags.read_bag`: its ``JointState`` messages on ``topic``
    (default ``/joint_states``), joints matched to ``joint_names`` by name.

    A run folder (with ``report.json`` and ``trajectories.npz``) is its system 2, the prototype
    of the testbench's experiments; ``RUN/system1.csv`` or ``RUN/system2.csv`` names the system
    (read from the CSV when the run wrote one, else from ``trajectories.npz``)."""
    p = Path(path)
    from equiv_bench.identify.bags import is_bag, read_bag  # bags build on this module's Log

    if is_bag(p):
        return _check_joints(read_bag(p, n_joints, joint_names, topic), n_joints, p)
    if p.is_dir():
        if (p / "report.json").is_file() and (p / "trajectories.npz").is_file():
            log = _read_run_npz(p, "system2")
            return _check_joints(log, n_joints, p)
        raise InputError(p, "<file>", str(p), "a log file, or a run folder (with report.json and trajectories.npz)")
    if p.name in RUN_CSV_NAMES and not p.exists() and (p.parent / "trajectories.npz").is_file():
        return _check_joints(_read_run_npz(p.parent, p.stem), n_joints, p)
    note_input(p)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise InputError(p, "<file>", str(p), "an existing log file (CSV)") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(p, "<file>", str(p), f"a readable UTF-8 CSV file ({type(exc).__name__})") from None
    lines = [(k + 1, line) for k, line in enumerate(text.splitlines())]
    comments = tuple(line.lstrip("#").strip() for _, line in lines if line.lstrip().startswith("#"))
    body = [(k, line) for k, line in lines if line.strip() and not line.lstrip().startswith("#")]
    if not body:
        raise InputError(p, "<header>", None, "a header line naming each column with its unit: t [s], q1 [rad], ..., tau1 [N*m], ...")
    first = _cells(body[0][1])
    if p.name in RUN_CSV_NAMES and first and first[0] == "t_s":
        log = _read_run_csv(p, body, first)
    else:
        log = _read_csv(p, body, first, comments, n_joints, joint_names)
    return _check_joints(log, n_joints, p)


def _check_joints(log: Log, n_joints: int | None, p: Path) -> Log:
    if n_joints is not None and log.n_joints != n_joints:
        raise InputError(p, "<header>", f"{log.n_joints} joints (q1..q{log.n_joints})", f"the {n_joints} joints of the system")
    return log


def _read_run_npz(folder: Path, label: str) -> Log:
    """A run folder's ``trajectories.npz``: system ``label``'s t, q, qd and actuator torque u (SI)."""
    f = folder / "trajectories.npz"
    try:
        with np.load(f, allow_pickle=False) as data:
            t, q, qd, u = (np.asarray(data[f"{label}/{k}"], dtype=float) for k in ("t", "q", "qd", "u"))
        info = json.loads((folder / "report.json").read_text())
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(f, label, None, f"a run folder's trajectories.npz with {label}/t, q, qd, u ({type(exc).__name__})") from None
    if len(t) < 2 or not np.all(np.diff(t) > 0) or not all(np.isfinite(a).all() for a in (t, q, qd, u)):
        raise InputError(f, f"{label}/t", len(t), "at least two rows of finite values with increasing time")
    systems = info.get("systems", {}) if isinstance(info, dict) else {}
    meta = {"run": str(folder), "experiment": info.get("experiment") if isinstance(info, dict) else None, "side": label,
            "system": systems.get(label, {}).get("name") if isinstance(systems.get(label), dict) else None}  # fmt: skip
    return Log(str(folder / f"{label}.csv"), Channel(t, q), Channel(t, u), Channel(t, qd), meta=meta)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in next(csv.reader([line]))]


def _unit_factor(file: Path, name: str, unit: str, dimension: Dimension, expected: str) -> float:
    key = f"column {name}"
    if not unit.strip():
        raise InputError(file, key, f"{name} []", f"{expected} inside the brackets")
    try:
        q = parse_quantity(f"1 {unit.strip()}", file=file, key=key)
    except InputError:
        raise InputError(file, key, f"{name} [{unit}]", f"{expected} that pint understands") from None
    if q.dimension != dimension:
        raise InputError(file, key, f"{name} [{unit}]", f"{expected}, not a unit of dimension {q.dimension}")
    return q.value


def _joint_columns(header: list[str], joint_names: list[str] | None) -> dict[str, str]:
    """``q_<joint>`` (``qd_``, ``tau_``) columns of named joints -> their numbered names (``q3``), the joints
    matched as a bag's are (:func:`match_names`); any other column is left as it is."""
    named = [m for cell in header if (h := _HEADER.match(cell)) and (m := re.fullmatch(r"(q|qd|tau)_(.+)", h.group(1)))]
    if not named or not joint_names:
        return {}
    given = list(dict.fromkeys(m.group(2) for m in named))
    found = match_names(given, joint_names)
    number = {given[k]: j + 1 for j, k in enumerate(found) if k is not None}
    return {m.group(0): f"{m.group(1)}{number[m.group(2)]}" for m in named if m.group(2) in number}


#: What may stand between a robot's prefix and a joint's name (``panda_joint1``, ``ur5e/joint1``).
SEPARATORS = "_/:.-"


def _prefixes(given: Sequence[str], model_names: Sequence[str]) -> list[tuple[str, str]]:
    """Every ``(given prefix, model prefix)`` (one of them empty) that some given name and model name differ by."""
    out: dict[tuple[str, str], None] = {("", ""): None}
    for b in given:
        for m in model_names:
            if len(b) > len(m) and b.endswith(m) and b[-len(m) - 1] in SEPARATORS:
                out[(b[: -len(m)], "")] = None
            elif len(m) > len(b) and m.endswith(b) and m[-len(b) - 1] in SEPARATORS:
                out[("", m[: -len(b)])] = None
    return list(out)


def match_names(given: Sequence[str], model_names: Sequence[str]) -> list[int | None]:
    """The index in ``given`` of each model joint (``None`` where none matches): by the same name, or with one
    robot prefix the same for every joint, on the log's side (``panda_joint1`` for ``joint1``) or on the
    model's; the exact names first, then the prefix that matches every model joint (so
    ``panda_finger_joint1`` does not take ``joint1`` from ``panda_joint1``), else the rule that matches most."""
    where = {b: k for k, b in enumerate(given)}
    best: list[int | None] = [None] * len(model_names)
    for gp, mp in _prefixes(given, model_names):
        found = [where.get(gp + m[len(mp) :]) if m.startswith(mp) else None for m in model_names]
        if all(k is not None for k in found):
            return found
        if sum(k is not None for k in found) > sum(k is not None for k in best):
            best = found
    return best


def _read_csv(
    file: Path, body: list[tuple[int, str]], header: list[str], comments: tuple[str, ...], n_joints: int | None = None,
    joint_names: list[str] | None = None,
) -> Log:  # fmt: skip
    columns: list[tuple[str, float]] = []
    renamed = _joint_columns(header, joint_names)
    for cell in header:
        m = _HEADER.match(cell)
        if not m:
            raise InputError(file, "<header>", cell, "columns named with their unit in brackets, e.g. 't [s]', 'q1 [rad]', 'tau1 [N*m]'")
        name, unit = renamed.get(m.group(1), m.group(1)), m.group(2)
        if any(name == c for c, _ in columns):
            raise InputError(file, f"column {name}", cell, "each column once")
        if name == "t":
            columns.append((name, _unit_factor(file, name, unit, TIME, "a time unit (s, ms)")))
            continue
        nm = _NAME.match(name)
        if not nm:
            named = f", or q_<joint> etc. with a joint of {', '.join(joint_names)}" if joint_names else ""
            raise InputError(file, f"column {name}", cell, f"a column named t, q<j>, qd<j> or tau<j> (j = 1 .. number of joints){named}")
        dim, expected, _ = SIGNALS[nm.group(1)]
        columns.append((name, _unit_factor(file, name, unit, dim, expected)))
    names = [c for c, _ in columns]
    if "t" not in names:
        raise InputError(file, "column t", None, "a time column 't [s]'")
    n = sum(1 for c in names if _NAME.match(c) and _NAME.match(c).group(1) == "q")  # type: ignore[union-attr]
    if n_joints is not None and n != n_joints:  # before the columns are paired: the count is the problem, not a missing tau
        angles = [c for c in names if _NAME.match(c) and _NAME.match(c).group(1) == "q"]  # type: ignore[union-attr]
        raise InputError(file, "<header>", f"{n} joint angle columns ({', '.join(angles) or 'none'})", f"the {n_joints} joints of the system: q1 .. q{n_joints}")
    for sig in ("q", "tau", "qd"):
        present = sorted(int(_NAME.match(c).group(2)) for c in names if _NAME.match(c) and _NAME.match(c).group(1) == sig)  # type: ignore[union-attr]
        if sig == "qd" and not present:
            continue
        want = list(range(1, max(n, 1) + 1))
        if present != want:
            missing = next((f"{sig}{j}" for j in want if j not in present), None) or f"{sig}{max(present)}"  # else an index beyond the angles'
            if missing in names:  # an index beyond the angles'
                raise InputError(file, f"column {missing}", None, f"{sig}1 .. {sig}{n}, one per joint as q1 .. q{n}")
            unit = SIGNALS[sig][2]
            raise InputError(file, f"column {missing}", None, f"a column '{missing} [{unit}]' ({sig}1 .. {sig}{max(n, 1)}, one per joint)")
    width = len(columns)
    data = np.full((len(body) - 1, width), np.nan)
    present_mask = np.zeros((len(body) - 1, width), dtype=bool)
    previous = -math.inf
    for row, (line_no, line) in enumerate(body[1:]):
        cells = _cells(line)
        if len(cells) != width:
            raise InputError(file, f"line {line_no}", line if len(line) <= 80 else line[:77] + "...", f"{width} cells, as the header has")
        for c, (cell, (name, factor)) in enumerate(zip(cells, columns, strict=True)):
            if not cell:
                if name == "t":
                    raise InputError(file, f"column t, line {line_no}", "", "a time on every line")
                continue
            try:
                value = float(cell)
            except ValueError:
                raise InputError(file, f"column {name}, line {line_no}", cell, "a number (leave the cell empty where the signal was not sampled)") from None
            if not math.isfinite(value):
                raise InputError(
                    file, f"column {name}, line {line_no}", cell, "a finite number (leave the cell empty where the signal was not sampled)"
                )
            data[row, c] = value * factor
            present_mask[row, c] = True
        t = data[row, names.index("t")]
        if not t > previous:
            t_factor = columns[names.index("t")][1]  # the message in the column's own unit, as the file writes it
            raise InputError(
                file, f"column t, line {line_no}", cells[names.index("t")],
                f"a time later than the line before's ({previous / t_factor:g} in the column's unit): times must increase",
            )  # fmt: skip
        previous = t
    if len(data) < 2:
        raise InputError(file, "<rows>", len(data), "at least two lines of samples")
    channels: dict[str, Channel] = {}
    for sig in ("q", "tau", "qd"):
        cols = [names.index(f"{sig}{j}") for j in range(1, n + 1) if f"{sig}{j}" in names]
        if not cols:
            continue
        rows = present_mask[:, cols[0]]
        for c in cols[1:]:
            odd = np.flatnonzero(present_mask[:, c] != rows)
            if odd.size:
                k = int(odd[0])
                line_no = body[1 + k][0]
                other = names[cols[0]]
                raise InputError(
                    file, f"column {names[c]}, line {line_no}", "" if not present_mask[k, c] else repr(float(data[k, c])),
                    f"a value exactly where {other} has one (the joints of {sig} are sampled together)",
                )  # fmt: skip
        if rows.sum() < 2:
            raise InputError(file, f"column {names[cols[0]]}", int(rows.sum()), "at least two samples")
        channels[sig] = Channel(t=data[rows, names.index("t")], values=data[rows][:, cols])
    return Log(source=str(file), q=channels["q"], tau=channels["tau"], qd=channels.get("qd"), comments=comments)


def _read_run_csv(file: Path, body: list[tuple[int, str]], header: list[str]) -> Log:
    """A run folder's ``systemN.csv``: ``t_s``, ``q_hat_j`` (= rad), ``qd_hat_j`` (x Omega), ``torque_Nm_j``."""
    label = file.stem
    report = file.parent / "report.json"
    try:
        info = json.loads(report.read_text())
        Omega = parse_quantity(info["systems"][label]["parameters"]["Omega"], file=report, key=f"systems.{label}.parameters.Omega").value
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(report, f"systems.{label}.parameters.Omega", None, f"the run's report.json beside {file.name} (for its Omega)") from None
    idx = {c: i for i, c in enumerate(header)}
    n = sum(1 for c in header if c.startswith("q_hat_"))
    need = ["t_s"] + [f"{s}_{j}" for s in ("q_hat", "qd_hat", "torque_Nm") for j in range(1, n + 1)]
    for c in need:
        if c not in idx:
            raise InputError(file, f"column {c}", None, "a run folder's system CSV with t_s, q_hat_j, qd_hat_j and torque_Nm_j")
    rows = []
    for line_no, line in body[1:]:
        cells = _cells(line)
        try:
            rows.append([float(cells[idx[c]]) for c in need])
        except (ValueError, IndexError):
            raise InputError(file, f"line {line_no}", line[:80], "numbers in every column of a run's system CSV") from None
    a = np.array(rows)
    if len(a) < 2 or not np.all(np.diff(a[:, 0]) > 0) or not np.isfinite(a).all():
        raise InputError(file, "<rows>", len(a), "at least two lines of finite numbers with increasing t_s")
    t = a[:, 0]
    q, qd, tau = a[:, 1 : 1 + n], a[:, 1 + n : 1 + 2 * n] * Omega, a[:, 1 + 2 * n : 1 + 3 * n]
    meta = {"run": str(file.parent), "experiment": info.get("experiment"), "side": label, "system": info["systems"][label].get("name")}
    return Log(str(file), Channel(t, q), Channel(t, tau), Channel(t, qd), meta=meta)


# ------------------------------------------------------------------ writing
def write_log(path: str | Path, log: Log, comments: tuple[str, ...] = ()) -> Path:
    """Write ``log`` as a CSV in SI units, one line per instant any signal was sampled (empty cells elsewhere)."""
    p = Path(path)
    channels = [("q", log.q), ("qd", log.qd), ("tau", log.tau)]
    channels = [(s, c) for s, c in channels if c is not None]
    times = np.unique(np.concatenate([c.t for _, c in channels]))
    n = log.n_joints
    header = ["t [s]"] + [f"{s}{j} [{SIGNALS[s][2]}]" for s, _ in channels for j in range(1, n + 1)]
    table = [[repr(float(t))] + [""] * (len(header) - 1) for t in times]
    col = 1
    for _, c in channels:
        rows = np.searchsorted(times, c.t)
        for r, values in zip(rows, c.values, strict=True):
            table[r][col : col + n] = [repr(float(v)) for v in values]
        col += n
    with p.open("w", newline="") as f:
        for line in comments:
            f.write(f"# {line}\n")
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(table)
    return p
