"""The design a prototype is identified against: the paper's rigid arm (a system file) or any arm (an MJCF model).

Identification (:mod:`~equiv_bench.identify.fit`, :mod:`~equiv_bench.identify.identify`) needs
the same few things of either: the joints a log names, the unknowns the motion can reveal with
their design values and physical bounds, the MuJoCo model with chosen values in place (the
plant, each joint driven by the logged torque through a torque motor of gear 1), and the
as-built design to write. :class:`SystemDesign` wraps a :class:`~equiv_bench.similitude.system.System`
(:mod:`~equiv_bench.identify.unknowns`); :class:`ModelDesign` wraps an MJCF file.

Measurement unknowns are the same for both: the transport ``delay`` of the torque command and
one encoder offset per joint (a log's angle is the true angle plus the offset: an encoder zeroed
a little off). Neither is a parameter of the arm; both are estimated with it.

Unknowns of an MJCF arm, by address (the form of ``errors:`` in experiment files):

- per controlled joint: ``joint.NAME.armature`` (rotor inertia), ``joint.NAME.damping``
  (viscous friction), ``joint.NAME.frictionloss`` (Coulomb friction), ``joint.NAME.offset`` (the
  encoder's), ``joint.NAME.gain`` (the torque actually applied per unit of logged command: a
  motor constant off; only on request, since with gravity it trades against the masses);
- per moving body, as ``mujoco.sysid`` parameterises inertia: ``body.NAME.mass`` and the centre
  of mass ``body.NAME.ipos[0..2]`` (``InertiaType.MassIpos``: the rotational inertia about the
  centre of mass is kept; any value is a real body), or ``body.NAME.inertia[0..9]``
  (``InertiaType.Pseudo``: the ten log-Cholesky parameters of the body's pseudo-inertia,
  mass, centre of mass and inertia tensor together, physically consistent for any value;
  instead of that body's mass and ``ipos``);
- ``delay``.

Default (``--unknowns auto``): every controlled joint's armature, damping, frictionloss and
offset, every moving body's mass and centre of mass, and the delay. Names may be patterns
(``joint.*.damping``, ``body.link[67].mass``); ``auto,body.link7.inertia`` adds to the default,
``-joint.joint1.offset`` removes.
"""

from __future__ import annotations

import fnmatch
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from mujoco import sysid

from equiv_bench.control.joints import JointMap
from equiv_bench.errors import InputError
from equiv_bench.identify.logs import Log
from equiv_bench.identify.unknowns import DELAY, NOT_FREED, NOT_SEEN, Unknown, as_built, candidates, default_free, log_scales
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import DIMENSIONLESS, FREQUENCY, INERTIA, LENGTH, MASS, TIME, TORQUE

#: The ten pseudo-inertia parameters of ``mujoco.sysid`` (log-Cholesky, Rucker and Wensing), in its order.
THETA = ("alpha", "d1", "d2", "d3", "s12", "s23", "s13", "t1", "t2", "t3")
#: Largest encoder offset an unknown may take (rad): an encoder zeroed this far off is a wrong zero, not an offset.
MAX_OFFSET = 0.1


def offset_name(design: Design, j: int) -> str:
    """The encoder-offset unknown of the design's ``j``-th joint (0-based)."""
    return f"q{j + 1}_offset" if isinstance(design, SystemDesign) else f"joint.{design.joint_names[j]}.offset"


def offset_unknown(name: str, j: int) -> Unknown:
    return Unknown(name, DIMENSIONLESS, 0.0, 0.0, 1e-3, -MAX_OFFSET, MAX_OFFSET,
                   "encoder offset: the logged angle minus the true angle", role="offset", joint=j)  # fmt: skip


def bias_unknown(name: str, j: int, tau_scale: float) -> Unknown:
    return Unknown(name, TORQUE, 0.0, 0.0, 0.01 * tau_scale, -tau_scale, tau_scale,
                   "torque sensor bias: the measured torque minus the true one", role="bias", joint=j, zero_is_absence=True)  # fmt: skip


def delay_unknown(Omega: float) -> Unknown:
    t0 = 1.0 / Omega
    return Unknown(DELAY, TIME, 0.0, 0.5e-3 * t0, 1e-3 * t0, 0.0, 0.25 * t0, "transport delay from a torque command to the joint", role="delay")


def expand(text: str | None, table: dict[str, Unknown], default: Sequence[str], source: str, not_seen: dict[str, str]) -> list[Unknown]:
    """The unknowns ``text`` names: comma-separated names or patterns; ``auto`` (or ``None``) is ``default``;
    ``-pattern`` removes. Order: the table's."""
    words = ["auto"] if text is None else [w.strip() for w in text.split(",") if w.strip()]
    if not words:
        raise InputError(source, "--unknowns", text, "a comma-separated list of unknowns to identify, or auto")
    chosen: list[str] = []
    for word in words:
        remove = word.startswith("-")
        pattern = word[1:] if remove else word
        names = list(default) if pattern == "auto" else [n for n in table if fnmatch.fnmatchcase(n, pattern) or n == pattern]
        if pattern.endswith(".inertia") and not names:  # a whole pseudo-inertia: its ten parameters
            names = [n for n in table if n.startswith(pattern + "[")]
        if not names:
            why = next((r for pat, r in not_seen.items() if re.fullmatch(pat.replace("{i}", "[1-9][0-9]*"), pattern)), None)
            expected = f"a parameter planar motion reveals ({why})" if why else f"one of {', '.join(list(table)[:12])}{' ...' if len(table) > 12 else ''} (or a pattern, or auto)"
            raise InputError(source, "--unknowns", pattern, expected)
        if remove:
            chosen = [n for n in chosen if n not in names]
        else:
            chosen += [n for n in names if n not in chosen]
    if not chosen:
        raise InputError(source, "--unknowns", text, "at least one unknown")
    _check_inertia_choice(chosen, source)
    return [table[n] for n in table if n in chosen]


def _check_inertia_choice(names: Sequence[str], source: str) -> None:
    """A body's pseudo-inertia replaces its mass and centre of mass: not both."""
    for n in names:
        m = re.fullmatch(r"body\.(.+)\.inertia\[\d\]", n)
        if m and any(x in names for x in (f"body.{m.group(1)}.mass", *(f"body.{m.group(1)}.ipos[{k}]" for k in range(3)))):
            raise InputError(source, "--unknowns", f"body.{m.group(1)}.inertia", f"either body.{m.group(1)}.inertia (mass, centre of mass and inertia together) or its mass and ipos, not both")


# ================================================================== the paper's rigid arm
@dataclass
class SystemDesign:
    """A system file's rigid arm (:mod:`~equiv_bench.identify.unknowns` knows what planar motion reveals)."""

    system: System

    kind = "system"
    #: Identification window (nondimensional time): the paper's two-link arm stays near its log over 2 / Omega.
    default_window = 2.0

    @property
    def name(self) -> str:
        return self.system.name

    @property
    def source(self) -> str:
        return self.system.source

    @property
    def n_joints(self) -> int:
        return self.system.n_joints

    @property
    def joint_names(self) -> list[str]:
        return [f"joint{j + 1}" for j in range(self.n_joints)]

    @property
    def Omega(self) -> float:
        return self.system.value("Omega")

    @property
    def joints(self) -> JointMap:
        return JointMap.first(self.n_joints)

    def timestep(self) -> float:
        from equiv_bench.models import build_model

        return build_model(self.system).opt.timestep

    def candidates(self, logs: Sequence[Log]) -> dict[str, Unknown]:
        table = {k: u for k, u in candidates(self.system, logs).items() if k != DELAY}
        table |= {offset_name(self, j): offset_unknown(offset_name(self, j), j) for j in range(self.n_joints)}
        tau_s = log_scales(logs)[0] if logs else np.ones(self.n_joints)
        table |= {f"tau{j + 1}_bias": bias_unknown(f"tau{j + 1}_bias", j, float(tau_s[j])) for j in range(self.n_joints)}
        return table | {DELAY: delay_unknown(self.Omega)}

    def default_unknowns(self, torque: str = "commanded") -> list[str]:
        names = default_free(self.system)
        if torque == "measured":  # a torque sensor's log: no delay, a bias per joint
            names = [n for n in names if n != DELAY] + [f"tau{j + 1}_bias" for j in range(self.n_joints)]
        return names

    def not_seen(self) -> dict[str, str]:
        return NOT_SEEN

    def values(self) -> dict[str, float]:
        return self.system.values()

    def model(self, values: dict[str, float]) -> mujoco.MjModel:
        from equiv_bench.models import build_spec

        return build_spec(self.as_built(values)).compile()

    def as_built(self, values: dict[str, float], name: str | None = None, description: str = "") -> System:
        return as_built(self.system, {k: v for k, v in values.items() if not _measurement(k)}, name=name, description=description)

    def plant_xml(self, side: Any, values: dict[str, float]) -> str:
        """An experiment side's plant MJCF with ``values`` in place (what ``run`` builds for it)."""
        from equiv_bench.models import build_xml

        return build_xml(self.as_built(values, name=f"{self.name}_as_built"))

    def held_at_design(self, free: Sequence[str]) -> list[str]:
        return [n for n in self.system.parameters if n not in free and n not in NOT_FREED and not _not_seen(n)]

    def not_seen_parameters(self) -> dict[str, str]:
        out = {}
        for pattern, why in NOT_SEEN.items():
            names = [pattern.format(i=i) for i in range(1, self.system.n_links + 1)] if "{i}" in pattern else [pattern]
            out |= {n: why for n in names if self.system.has(n)}
        return out

    def write(self, path: Path) -> None:
        self.system.write(path)

    def write_as_built(self, values: dict[str, float], path: Path) -> str:
        self.as_built(values, name=f"{self.name}_as_built").write(path)
        return path.name

    @property
    def as_built_file(self) -> str:
        return "as_built.yaml"

    @property
    def design_file(self) -> str:
        return "design.yaml"

    def same_as(self, other: SystemDesign | ModelDesign) -> list[str]:
        """The parameters in which ``other`` differs from this design (empty: the same design)."""
        if not isinstance(other, SystemDesign):
            return ["kind (a system file, not an MJCF model)"]
        import math

        mine, theirs = self.values(), other.values()
        return sorted(k for k in set(mine) | set(theirs) if not math.isclose(mine.get(k, 0.0), theirs.get(k, 0.0), rel_tol=1e-9, abs_tol=0.0))


def _measurement(name: str) -> bool:
    """A unknown of the log's hardware (delay, encoder offset, torque sensor bias), not of the arm."""
    return name == DELAY or name.endswith(("_offset", ".offset", "_bias", ".torque_bias"))


def _not_seen(name: str) -> bool:
    return any(re.fullmatch(p.replace("{i}", "[1-9][0-9]*"), name) for p in NOT_SEEN)


# ================================================================== any arm, as MJCF
@dataclass
class ModelDesign:
    """An MJCF model of an arm: its named hinge joints are driven by the log's torques (torque motors of gear 1)."""

    path: Path
    spec: mujoco.MjSpec  #: the file's spec, every moving body's inertial made explicit
    joint_names: list[str]
    name: str
    _model: mujoco.MjModel = field(repr=False, default=None)  # type: ignore[assignment]

    kind = "model"
    #: Identification window (nondimensional time): an arm of many joints, replayed open loop from a
    #: window's start, drifts from its log sooner (measured on a 7-joint arm: from 2 / Omega the fit
    #: stalled at 20 times the noise; from 0.5 / Omega it reached the noise floor).
    default_window = 0.5

    @classmethod
    def load(cls, path: str | Path, joints: Sequence[str] | None = None, *, others_held: bool = False) -> ModelDesign:
        """``others_held``: degrees of freedom the log does not record (a gripper's fingers) are allowed, held at
        the model's ``qpos0`` (measured torques: the inverse dynamics of the logged joints needs no more)."""
        from equiv_bench.mjcf import load_spec

        p = Path(path)
        spec = load_spec(p)
        model = _compile(spec, p)
        hinges = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
        names = list(joints) if joints else [h for h in hinges if h]
        if not names:
            raise InputError(p, "joints", None, "an arm with named hinge joints (the log's q1..qn, or q_<joint> columns)")
        for n in names:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
            if j < 0 or model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                raise InputError(p, "joints", n, f"a named hinge joint of the model: {', '.join(h for h in hinges if h)}")
        jm = JointMap.of_model(model, names, range(len(names)))
        if not jm.covers_all_dofs(model) and not others_held:
            others = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, int(model.dof_jntid[d])) or f"#{int(model.dof_jntid[d])}"
                      for d in range(model.nv) if d not in jm.dofs]  # fmt: skip
            raise InputError(p, "joints", names, f"every degree of freedom of the model driven by the log (also {', '.join(dict.fromkeys(others))}): a log records them all")
        _explicit_inertials(spec, model)
        return cls(p, spec, names, spec.modelname or p.stem, model)

    @classmethod
    def from_xml(cls, xml: str, name: str, joints: Sequence[str]) -> ModelDesign:
        """A design from MJCF text (an experiment side's nominal model; its added motors are ignored)."""
        spec = mujoco.MjSpec.from_string(xml)
        source = Path(f"<{name}>")
        model = _compile(spec.copy(), source)
        _explicit_inertials(spec, model)
        return cls(source, spec, list(joints), name, model)

    # ------------------------------------------------------------ what the interface needs
    @property
    def source(self) -> str:
        return str(self.path)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def nominal(self) -> mujoco.MjModel:
        return self._model

    @property
    def joints(self) -> JointMap:
        m = self.plant_model({})
        return JointMap.of_model(m, self.joint_names, [m.nu - self.n_joints + j for j in range(self.n_joints)])

    @property
    def Omega(self) -> float:
        from equiv_bench.mjcf.check import reference_base

        return 1.0 / reference_base(self._model, 1).ratios[2]

    def timestep(self) -> float:
        return float(self._model.opt.timestep)

    def moving_bodies(self) -> list[str]:
        m = self._model
        out = []
        for b in range(1, m.nbody):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b)
            if name and m.body_weldid[b] != 0 and m.body_mass[b] > 0:
                out.append(name)
        return out

    def candidates(self, logs: Sequence[Log]) -> dict[str, Unknown]:
        m = self._model
        tau_s, qd_s = log_scales(logs) if logs else (np.ones(self.n_joints), np.ones(self.n_joints))
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        table: dict[str, Unknown] = {}
        for j, name in enumerate(self.joint_names):
            js = self.spec.joint(name)
            dof = int(m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)])
            inertia = float(m.dof_M0[dof])  # the joint's inertia at the model's reference pose
            a, c, f = float(js.armature), float(np.atleast_1d(js.damping)[0]), float(js.frictionloss)
            cv = tau_s[j] / qd_s[j]
            table[f"joint.{name}.armature"] = Unknown(f"joint.{name}.armature", INERTIA, a, a, max(a, 0.01 * inertia), 0.0,
                                                      10 * max(a, 0.1 * inertia), "rotor inertia (armature)")  # fmt: skip
            table[f"joint.{name}.damping"] = Unknown(f"joint.{name}.damping", TORQUE / FREQUENCY, c, c or 1e-4 * cv, c or 0.01 * cv, 0.0,
                                                     max(5 * c, cv), "viscous friction (damping)")  # fmt: skip
            table[f"joint.{name}.frictionloss"] = Unknown(f"joint.{name}.frictionloss", TORQUE, f, f or 1e-4 * tau_s[j], f or 0.01 * tau_s[j],
                                                          0.0, max(5 * f, tau_s[j]), "Coulomb friction (frictionloss)")  # fmt: skip
            table[f"joint.{name}.offset"] = offset_unknown(f"joint.{name}.offset", j)
            table[f"joint.{name}.torque_bias"] = bias_unknown(f"joint.{name}.torque_bias", j, float(tau_s[j]))
            table[f"joint.{name}.gain"] = Unknown(f"joint.{name}.gain", DIMENSIONLESS, 1.0, 1.0, 1.0, 0.5, 2.0,
                                                  "torque applied per unit of logged command (a motor constant off)", role="gain", joint=j,
                                                  zero_is_absence=False)  # fmt: skip
        extent = float(m.stat.extent)
        for body in self.moving_bodies():
            b = self.spec.body(body)
            mass = float(b.mass)
            table[f"body.{body}.mass"] = Unknown(f"body.{body}.mass", MASS, mass, mass, mass, 0.2 * mass, 5 * mass, "link mass")
            for k in range(3):
                c = float(b.ipos[k])
                table[f"body.{body}.ipos[{k}]"] = Unknown(f"body.{body}.ipos[{k}]", LENGTH, c, c, 0.05 * extent, c - 0.5 * extent, c + 0.5 * extent,
                                                          f"centre of mass, {'xyz'[k]} in the body frame", zero_is_absence=False)  # fmt: skip
            try:
                theta = self.theta0(body)
            except np.linalg.LinAlgError:  # a point mass (no rotational inertia): no pseudo-inertia to parameterise
                continue
            lows, highs = _theta_bounds(theta)
            for k, what in enumerate(THETA):
                table[f"body.{body}.inertia[{k}]"] = Unknown(
                    f"body.{body}.inertia[{k}]", DIMENSIONLESS, float(theta[k]), float(theta[k]), 0.1 if k < 4 else max(abs(float(theta[k])), 0.05),
                    float(lows[k]), float(highs[k]), f"pseudo-inertia parameter {what} (mujoco.sysid, InertiaType.Pseudo)", role="theta",
                    zero_is_absence=False,
                )  # fmt: skip
        return table | {DELAY: delay_unknown(self.Omega)}

    def default_unknowns(self, torque: str = "commanded") -> list[str]:
        """Commanded torques: joint armature, damping, frictionloss and offset, body mass and centre of mass, the
        delay. Measured (joint torque sensors, a problem linear in the inertial parameters): joint armature,
        damping, frictionloss and torque bias, and every moving body's whole pseudo-inertia."""
        if torque == "measured":
            names = [f"joint.{j}.{a}" for j in self.joint_names for a in ("armature", "damping", "frictionloss", "torque_bias")]
            table = self.candidates([])
            return names + [n for b in self.moving_bodies() for n in (f"body.{b}.inertia[{k}]" for k in range(10)) if n in table]
        names = [f"joint.{j}.{a}" for j in self.joint_names for a in ("armature", "damping", "frictionloss", "offset")]
        names += [f"body.{b}.{a}" for b in self.moving_bodies() for a in ("mass", "ipos[0]", "ipos[1]", "ipos[2]")]
        return [*names, DELAY]

    def not_seen(self) -> dict[str, str]:
        return {}

    def not_seen_parameters(self) -> dict[str, str]:
        return {}

    def values(self) -> dict[str, float]:
        return {n: u.design for n, u in self.candidates([]).items()}

    def held_at_design(self, free: Sequence[str]) -> list[str]:
        return [n for n in self.default_unknowns() if n not in free and n != DELAY]

    # ------------------------------------------------------------ models
    def apply(self, spec: mujoco.MjSpec, values: dict[str, float], joints: Sequence[str] | None = None) -> None:
        """Write ``values`` (addresses, SI) into ``spec``; measurement unknowns (offset, delay) are not the model's."""
        thetas: dict[str, dict[int, float]] = {}
        full: dict[str, dict[int, float]] = {}
        for name, v in values.items():
            if _measurement(name):
                continue
            m = re.fullmatch(r"(joint|body)\.(.+)\.(armature|damping|frictionloss|gain|mass|ipos|inertia|fullinertia)(?:\[(\d)\])?", name)
            if m is None:
                raise KeyError(name)
            kind, element, attr, index = m.group(1), m.group(2), m.group(3), m.group(4)
            if kind == "joint" and attr == "gain":
                motor = spec.actuator(f"equiv_motor_{element}")
                if motor is not None:
                    motor.gear = [float(v), 0, 0, 0, 0, 0]
                continue
            obj = spec.joint(element) if kind == "joint" else spec.body(element)
            if attr == "damping":
                obj.damping = [float(v), 0.0, 0.0]
            elif attr == "ipos":
                pos = np.array(obj.ipos, dtype=float)
                pos[int(index)] = v
                obj.ipos = pos
            elif attr == "inertia":
                thetas.setdefault(element, {})[int(index)] = float(v)
            elif attr == "fullinertia":
                full.setdefault(element, {})[int(index)] = float(v)
            else:
                setattr(obj, attr, float(v))
        for body in thetas:  # inertia[k] rebuilds the body's mass and centre of mass from the design's: both would drop one
            mixed = sorted(n for n in values if n.startswith(f"body.{body}.") and not n.startswith(f"body.{body}.inertia["))
            if mixed:
                raise InputError(self.source, f"body.{body}", mixed,
                                 f"either body.{body}.inertia[k] (the ten log-Cholesky parameters: mass, centre of mass and inertia "
                                 "together) or its mass, ipos and fullinertia, not both")  # fmt: skip
        for body, parts in full.items():
            write_fullinertia(spec.body(body), parts)
        for body, parts in thetas.items():
            theta = self.theta0(body).copy()
            for k, v in parts.items():
                theta[k] = v
            write_theta(spec.body(body), theta)

    def theta0(self, body: str) -> np.ndarray:
        """The design body's ten pseudo-inertia parameters (``mujoco.sysid``'s, computed once: each call compiles)."""
        cache = self.__dict__.setdefault("_thetas", {})
        if body not in cache:
            cache[body] = sysid.model_modifier.theta_inertia_from_body(self.spec, body)
        return cache[body]

    def plant_spec(self, values: dict[str, float]) -> mujoco.MjSpec:
        """The identification plant: the design with ``values``, each joint driven by an added torque motor of gear 1."""
        from equiv_bench.experiment.arms import add_motors

        spec = self.spec.copy()
        add_motors(spec, self._model, self.joint_names)
        self.apply(spec, values)
        return spec

    def plant_model(self, values: dict[str, float]) -> mujoco.MjModel:
        return _compile(self.plant_spec(values), self.path)

    def model(self, values: dict[str, float]) -> mujoco.MjModel:
        return self.plant_model(values)

    def plant_xml(self, side: Any, values: dict[str, float]) -> str:
        """An experiment side's plant MJCF (its own actuation edits, ``side.model.xml``) with ``values`` in place."""
        from equiv_bench.mjcf.transform import scaled_xml

        spec = mujoco.MjSpec.from_string(side.model.xml)
        _explicit_inertials(spec, _compile(spec.copy(), self.path))
        self.apply(spec, values)
        return scaled_xml(spec)

    def as_built_spec(self, values: dict[str, float]) -> mujoco.MjSpec:
        spec = self.spec.copy()
        self.apply(spec, values)
        spec.modelname = f"{self.name}_as_built"
        return spec

    def write(self, path: Path) -> None:
        from equiv_bench.mjcf.transform import scaled_xml

        path.write_text(scaled_xml(self.spec.copy()))

    def write_as_built(self, values: dict[str, float], path: Path) -> str:
        from equiv_bench.errors import EquivBenchError
        from equiv_bench.mjcf.transform import scaled_xml

        try:
            text = scaled_xml(self.as_built_spec(values))
        except ValueError as e:  # MuJoCo refuses a body its compiler cannot accept: one line, nothing written
            raise EquivBenchError(f"{self.source}: the identified model is not one MuJoCo can compile ({' '.join(str(e).split())}); "
                                  "identify with fewer unknowns (--unknowns) or a longer, richer log") from None  # fmt: skip
        path.write_text(text)
        return path.name

    @property
    def as_built_file(self) -> str:
        return "as_built.xml"

    @property
    def design_file(self) -> str:
        return "design.xml"

    def same_as(self, other: SystemDesign | ModelDesign) -> list[str]:
        if not isinstance(other, ModelDesign):
            return ["kind (an MJCF model, not a system file)"]
        mine, theirs = self.values(), other.values()
        out = [k for k in mine if k not in theirs or not np.isclose(mine[k], theirs[k], rtol=1e-9, atol=1e-12)]
        return sorted(out + [k for k in theirs if k not in mine])


def _compile(spec: mujoco.MjSpec, source: Path) -> mujoco.MjModel:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return spec.compile()
        except ValueError as exc:
            raise InputError(source, "model", " ".join(str(exc).split())[:200], "an MJCF model MuJoCo compiles") from None


def _explicit_inertials(spec: mujoco.MjSpec, model: mujoco.MjModel) -> None:
    """Every body with mass gets the explicit inertial MuJoCo compiled for it (from its geoms, where it had
    none), so a mass or centre of mass can be changed alone (``mujoco.sysid``'s inference, done once)."""
    for b in range(1, model.nbody):
        body = spec.bodies[b] if len(spec.bodies) == model.nbody else None
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        body = spec.body(name) if name else body
        if body is None or body.explicitinertial or model.body_mass[b] <= 0:
            continue
        body.explicitinertial = True
        body.mass = float(model.body_mass[b])
        body.ipos = np.array(model.body_ipos[b])
        body.iquat = np.array(model.body_iquat[b])
        body.inertia = np.array(model.body_inertia[b])
        body.fullinertia = np.full(6, np.nan)
        body.ialt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT


def theta_pi(theta: np.ndarray) -> np.ndarray:
    """The ten inertial parameters ``[m, m c, Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` (about the body's origin, in its
    frame) of ``mujoco.sysid``'s pseudo-inertia parameters."""
    pi = sysid.model_modifier.pi_from_theta(theta)
    inertia = pi[4:].reshape(3, 3)
    return np.array([pi[0], *pi[1:4], inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]])


def write_theta(body: mujoco.MjsBody, theta: np.ndarray) -> None:
    """The body's explicit inertial from pseudo-inertia parameters: what ``mujoco.sysid.apply_body_theta_inertia``
    writes, without its inference (a compile of the whole spec per call)."""
    pi = theta_pi(theta)
    m, c = float(pi[0]), pi[1:4] / pi[0]
    I_o = np.array([[pi[4], pi[7], pi[8]], [pi[7], pi[5], pi[9]], [pi[8], pi[9], pi[6]]])
    I_c = I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    body.explicitinertial = True
    body.mass = m
    body.ipos = c
    body.inertia = np.zeros(3)
    body.iquat = np.array([1.0, 0.0, 0.0, 0.0])
    body.fullinertia = np.array([I_c[0, 0], I_c[1, 1], I_c[2, 2], I_c[0, 1], I_c[0, 2], I_c[1, 2]])


def body_com_inertia(body: mujoco.MjsBody) -> np.ndarray:
    """A spec body's 3x3 inertia about its centre of mass, in the body frame (from ``fullinertia``, or ``inertia`` and ``iquat``)."""
    f = np.asarray(body.fullinertia, dtype=float)
    if np.all(np.isfinite(f)) and np.any(f != 0):
        return np.array([[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]])
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(body.iquat, dtype=float) / np.linalg.norm(body.iquat))
    R = R.reshape(3, 3)
    return R @ np.diag(np.asarray(body.inertia, dtype=float)) @ R.T


def write_fullinertia(body: mujoco.MjsBody, parts: dict[int, float]) -> None:
    """Set components of a body's inertia about its centre of mass (``Ixx Iyy Izz Ixy Ixz Iyz`` in the body frame)."""
    I_c = body_com_inertia(body)
    six = [I_c[0, 0], I_c[1, 1], I_c[2, 2], I_c[0, 1], I_c[0, 2], I_c[1, 2]]
    for k, v in parts.items():
        six[k] = v
    body.explicitinertial = True
    body.inertia = np.zeros(3)
    body.iquat = np.array([1.0, 0.0, 0.0, 0.0])
    body.fullinertia = np.array(six, dtype=float)


def _theta_bounds(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``mujoco.sysid.body_inertia_param``'s default bounds of the pseudo-inertia parameters."""
    lo, hi = np.array(theta, dtype=float), np.array(theta, dtype=float)
    lo[0], hi[0] = theta[0] + 0.5 * np.log(0.1), theta[0] + 0.5 * np.log(10.0)  # mass x [0.1, 10]
    lo[1:4], hi[1:4] = theta[1:4] + 0.5 * np.log(0.5), theta[1:4] + 0.5 * np.log(2.0)  # stretch x [0.5, 2]
    lo[4:10], hi[4:10] = theta[4:10] - 0.5, theta[4:10] + 0.5  # shear and translation +-0.5
    return lo, hi


Design = SystemDesign | ModelDesign


def load_design(path: str | Path, joints: Sequence[str] | None = None, *, others_held: bool = False) -> Design:
    """A system file (YAML) or an MJCF model (.xml) as the design to identify against (``others_held``:
    :meth:`ModelDesign.load`)."""
    from equiv_bench.similitude.system import load_system

    p = Path(path)
    if p.suffix.lower() == ".xml":
        return ModelDesign.load(p, joints, others_held=others_held)
    if joints:
        raise InputError("<argument>", "--joints", ",".join(joints), "no --joints with a system file (its joints are joint1 .. jointn)")
    system = load_system(p)
    if system.kind != "rigid_arm":
        raise InputError(p, "kind", system.kind, "a rigid_arm system file, or an MJCF model of any arm (identification of a flexible link is not covered)")
    return SystemDesign(system)


def design_of(obj: Any) -> Design:
    """A :class:`Design` for a System (as the older call sites pass) or a Design as it is."""
    return SystemDesign(obj) if isinstance(obj, System) else obj


__all__ = ["THETA", "Design", "ModelDesign", "SystemDesign", "delay_unknown", "design_of", "expand", "load_design", "offset_name", "offset_unknown"]
