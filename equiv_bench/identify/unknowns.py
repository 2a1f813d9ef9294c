"""What a log of a planar arm can reveal: the unknown parameters, their bounds, and the as-built system.

The generated rigid arm moves in a vertical plane about joint axes along y
(:mod:`equiv_bench.models.rigid_arm`), so its motion depends on each link's mass ``m_i``,
centre-of-mass offset ``lc_i`` and inertia ``J_i^yy`` about the joint axis, on the rotor
inertias ``I_j^h`` (armature), joint friction (viscous ``c_vj``: damping; Coulomb ``f_cj``:
frictionloss), the joint masses ``M_j`` (j >= 2), the link lengths and a payload ``m_p, J_p``
at the tip. It does not depend on ``J_i^xx`` and ``J_i^zz`` (rotations about the link's own
axis and about the vertical never happen), on ``M_1`` (a point mass on the base axis) or on
the radii ``r_i`` (visual): those can never be identified from planar motion, and an as-built
system keeps their design values.

Physically consistent inertias: a change of ``J_i^yy`` is a change of the mass distribution
along the link (``int x^2 dm``), which changes ``J_i^zz`` by the same amount and leaves
``J_i^xx`` alone, so the as-built ``J_i^zz`` follows ``J_i^yy`` (:func:`as_built`) and the
principal inertias stay those of a real body; the bounds keep every value physical (masses and
inertias positive, the triangle inequality, ``0 <= lc_i <= l_i``, friction ``>= 0``).

``delay`` is not a parameter of the arm but of its controller hardware: the transport delay
between a torque command (the log's time stamp) and its action on the joint.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.identify.logs import Log
from equiv_bench.similitude.parameters import find_spec
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import TIME, Dimension, Quantity, format_si, unit_name

#: Parameters the planar motion never sees, by pattern, with the reason.
NOT_SEEN: dict[str, str] = {
    "J{i}xx": "inertia about the link's own axis: a planar arm never turns about it",
    "J{i}zz": "inertia about the link's z axis: a planar arm never turns about it (as built, it follows J_yy)",
    "r{i}": "the link's radius is visual only",
    "M1": "joint 1's mass sits on the base axis and never moves",
}
#: Parameters known better from other sources than from the log (measured geometry, the site's gravity, the time scale).
NOT_FREED = ("g", "Omega", "tau_max")
DELAY = "delay"


@dataclass(frozen=True)
class Unknown:
    """One unknown: its design value, where the fit starts, its typical magnitude and physical bounds (SI)."""

    name: str
    dimension: Dimension
    design: float  #: 0 when the design lacks it (friction, payload, delay)
    start: float
    scale: float  #: typical magnitude: finite-difference steps and the solver's scaling
    lower: float
    upper: float
    description: str
    role: str = "model"
    """``model`` (a parameter of the arm), ``delay``, ``offset`` (a joint's encoder), ``gain`` (a joint's
    motor constant) or ``theta`` (a pseudo-inertia parameter of ``mujoco.sysid``)."""
    joint: int | None = None  #: the joint (0-based) an offset or gain belongs to
    zero_is_absence: bool = True
    """0 means "not there" (a mass, friction, a delay, an offset): the unknown is unidentifiable when its
    interval is wider than its value (the log cannot tell it from 0). ``False`` for a coordinate (a
    centre of mass on the axis, a pseudo-inertia parameter): wider than its typical magnitude."""

    @property
    def unit(self) -> str:
        return unit_name(self.dimension)

    def magnitude(self, value: float) -> float:
        """What an interval is compared with to call the unknown identifiable."""
        return abs(value) if self.zero_is_absence else max(abs(value), self.scale)


def _link_count(design: System) -> int:
    if design.kind != "rigid_arm":
        raise InputError(design.source, "kind", design.kind, "a rigid_arm system (identification covers the planar rigid arm)")
    return design.n_links


def log_scales(logs: Sequence[Log]) -> tuple[np.ndarray, np.ndarray]:
    """Typical joint torque (max |tau|) and speed (99th percentile of |dq/dt|) over the logs, per joint."""
    tau = np.max([np.max(np.abs(lg.tau.values), axis=0) for lg in logs], axis=0)
    speeds = []
    for lg in logs:
        v = np.abs(np.diff(lg.q.values, axis=0) / np.diff(lg.q.t)[:, None])
        speeds.append(np.percentile(v, 99, axis=0))
    qd = np.max(speeds, axis=0)
    return np.maximum(tau, 1e-12), np.maximum(qd, 1e-12)


def candidates(design: System, logs: Sequence[Log]) -> dict[str, Unknown]:
    """Every parameter of ``design`` (or missing from it) that planar motion can reveal, and the delay."""
    n = _link_count(design)
    tau_s, qd_s = log_scales(logs)
    out: dict[str, Unknown] = {}

    def add(name: str, lower: float, upper: float, scale: float, start: float | None = None) -> None:
        spec = find_spec(design.kind, name)
        dim = spec[0].dimension if spec else TIME
        d = design.get(name, 0.0)
        s = d if d > 0 else scale
        begin = d if start is None else start
        out[name] = Unknown(name, dim, d, min(max(begin, lower), upper), s, lower, upper, spec[0].description if spec else "")

    for i in range(1, n + 1):
        m, length = design.value(f"m{i}"), design.value(f"l{i}")
        lc = design.get(f"lc{i}", length / 2)
        jxx, jyy, jzz = (design.value(f"J{i}{a}") for a in ("xx", "yy", "zz"))
        diff = jzz - jyy  # kept by as_built()
        add(f"m{i}", 0.2 * m, 5 * m, m)
        # J_yy > 0, J_zz = J_yy + diff > 0, J_xx <= J_yy + J_zz, |J_yy - J_zz| <= J_xx holds as in the design.
        low = max(0.0, -diff, (jxx - diff) / 2) * (1 + 1e-9) + 1e-12 * jyy
        add(f"J{i}yy", max(low, 0.05 * jyy), 5 * jyy, jyy)
        add(f"lc{i}", 0.0, length, lc)
        add(f"l{i}", 0.5 * length, 2 * length, length)
        ih = design.value(f"Ih{i}")
        link = jyy + m * lc**2
        add(f"Ih{i}", 0.0, 10 * max(ih, 0.1 * link), max(ih, 0.01 * link))
        cv_scale = tau_s[i - 1] / qd_s[i - 1]
        add(f"cv{i}", 0.0, max(5 * design.get(f"cv{i}", 0.0), cv_scale), 0.01 * cv_scale, start=design.get(f"cv{i}", 0.0) or 1e-4 * cv_scale)
        add(f"fc{i}", 0.0, max(5 * design.get(f"fc{i}", 0.0), tau_s[i - 1]), 0.01 * tau_s[i - 1], start=design.get(f"fc{i}", 0.0) or 1e-4 * tau_s[i - 1])
        if i >= 2:
            M = design.value(f"M{i}")
            add(f"M{i}", 0.0, 5 * max(M, 0.1 * m), max(M, 0.01 * m))
    mn, jn = design.value(f"m{n}"), design.value(f"J{n}yy")
    add("mp", 0.0, 10 * max(design.get("mp", 0.0), mn), max(design.get("mp", 0.0), 0.01 * mn), start=design.get("mp", 0.0) or 1e-3 * mn)
    add("Jp", 0.0, 10 * max(design.get("Jp", 0.0), jn), max(design.get("Jp", 0.0), 0.01 * jn))
    t0 = 1.0 / design.value("Omega")
    out[DELAY] = Unknown(DELAY, TIME, 0.0, 0.5e-3 * t0, 1e-3 * t0, 0.0, 0.25 * t0, "transport delay from a torque command to the joint", role="delay")
    return out


def default_free(design: System) -> list[str]:
    """What is identified unless ``--free`` says otherwise: every link's m and J_yy, every joint's
    armature, viscous and Coulomb friction, the payload if the design has one, and the delay.

    Held at design unless named: centre-of-mass offsets and lengths (measured geometry), joint masses."""
    n = _link_count(design)
    names = [name for i in range(1, n + 1) for name in (f"m{i}", f"J{i}yy", f"Ih{i}", f"cv{i}", f"fc{i}")]
    if design.has("mp"):
        names.append("mp")
    return [*names, DELAY]


def parse_free(text: str | None, design: System, logs: Sequence[Log], source: str = "<argument>") -> list[Unknown]:
    """The unknowns named by ``--free`` (comma separated; ``auto`` or ``None``: :func:`default_free`)."""
    table = candidates(design, logs)
    if text is None or text.strip() == "auto":
        names = default_free(design)
    else:
        names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise InputError(source, "--free", text, "a comma-separated list of parameters to identify, or auto")
    out = []
    for name in names:
        if name not in table:
            why = next((r for pat, r in NOT_SEEN.items() if re.fullmatch(pat.replace("{i}", "[1-9][0-9]*"), name)), None)
            expected = (
                f"a parameter planar motion reveals ({why})" if why else f"one of {', '.join(table)} (or auto)"
            )
            raise InputError(source, "--free", name, expected)
        if name in (u.name for u in out):
            raise InputError(source, "--free", name, "each parameter once")
        out.append(table[name])
    return out


def as_built(design: System, values: Mapping[str, float], name: str | None = None, description: str = "") -> System:
    """``design`` with ``values`` (SI) in place; ``J_i^zz`` follows ``J_i^yy`` (module docstring); the delay is not a system parameter."""
    params = dict(design.parameters)
    for key, v in values.items():
        if key == DELAY:
            continue
        spec = find_spec(design.kind, key)
        if spec is None:
            raise KeyError(key)
        dim = spec[0].dimension
        params[key] = Quantity(float(v), dim, format_si(float(v), dim))
        m = re.fullmatch(r"J([1-9][0-9]*)yy", key)
        if m:
            zz = f"J{m.group(1)}zz"
            z = design.value(zz) + float(v) - design.value(key)
            params[zz] = Quantity(z, dim, format_si(z, dim))
    if "Jp" in params and "mp" not in params:
        mass = Quantity(0.0, find_spec(design.kind, "mp")[0].dimension, "0.0 kg")  # type: ignore[index]
        params["mp"] = mass
    return replace(
        design,
        name=name or design.name,
        parameters=params,
        description=description or design.description,
        source=f"{design.source} (as built)",
    )


def relative_change(design: float, value: float) -> float:
    """``(value - design) / design``; inf when the design value is 0 and the value is not."""
    if design == 0:
        return 0.0 if value == 0 else math.inf
    return (value - design) / design
