"""The similitude transform of a MuJoCo model, and the check that both models move alike.

Three ratios of system 2 to system 1 fix the transform: ``s_M`` (mass), ``s_L`` (length) and
``s_T`` (time). A quantity of dimension ``M^a L^b T^c`` becomes

    q2 = s_M^a s_L^b s_T^c q1

(:class:`equiv_bench.similitude.scaling.ScaleFactors` with the base ``(M, L, T)`` computes every factor).
Angles and dimensionless coefficients are untouched. Two models related this way obey the same
nondimensional equations of motion, and with the timestep scaled too, MuJoCo's discrete
dynamics are the same map on the nondimensional state: the trajectories agree to rounding
(as long as no constraint solver with a dimensional stopping rule is involved, see
``docs/scaling_models.md``).

The transform edits an :class:`mujoco.MjSpec` element by element. For every element kind it knows
which attributes it scales (by which dimension) and which are dimensionless; any other attribute
whose value differs from MuJoCo's default, and every feature it cannot scale (plugins, flexes,
muscles, user data, ...), is collected and reported as one :class:`InputError`: nothing
dimensional is ever copied silently.

Generalised coordinates. A joint's coordinate ``Q`` is a length for slide joints and an angle
(dimensionless) for hinge and ball joints; its generalised force is ``F_Q = E / Q`` with
``E = M L^2 T^-2`` (a force for slides, a torque for hinges). Joint stiffness ``F_Q/Q``,
damping ``F_Q T/Q``, armature ``F_Q T^2/Q``, frictionloss ``F_Q``, ranges, ``ref`` and
``springref`` ``Q``. A fixed tendon takes the ``Q`` of its joints (coefficients dimensionless), a
spatial tendon is a length.

Actuators. ``gear`` is dimensionless for joint, tendon, slider-crank and body transmissions (so
the actuator length has the ``Q`` of its target and its force is ``F_Q``); for site and free-joint
transmissions ``gear[3:6]`` is a length (torque = force * gear). The control ``ctrl`` has the
dimension of what it commands: a position setpoint ``Q`` (``input="pos"`` or a fixed-gain servo with
``gainprm[0] == -biasprm[1]``), a velocity setpoint ``Q/T``, a pressure ``F_Q/L^2`` (cylinder), and
otherwise (a motor: ``force = gainprm[0] * ctrl``) the actuator force ``F_Q`` itself, so a motor's
``gainprm[0]`` stays 1 and ``ctrl`` is the joint torque (the convention of ``equiv_bench.models``).
An affine-gain command (a damper) is dimensionless. The gain carries ``F_Q / [input]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from equiv_bench.errors import InputError
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import (
    ACCELERATION,
    DIMENSIONLESS,
    FORCE,
    FREQUENCY,
    LENGTH,
    MASS,
    TIME,
    TORQUE,
    Dimension,
    parse_quantity,
)

# ------------------------------------------------------------------ dimensions
ENERGY = TORQUE  #: ``M L^2 T^-2``: a generalised force times its coordinate
VELOCITY = Dimension.of(L=1, T=-1)
DENSITY = Dimension.of(M=1, L=-3)
AREAL_DENSITY = Dimension.of(M=1, L=-2)
VISCOSITY = Dimension.of(M=1, L=-1, T=-1)
ANGULAR_MOMENTUM = Dimension.of(M=1, L=2, T=-1)
PRESSURE = Dimension.of(M=1, L=-1, T=-2)

#: Base of every model transform: mass, length, time.
BASE_NAMES: tuple[str, str, str] = ("M", "L", "T")
BASE_DIMENSIONS: tuple[Dimension, Dimension, Dimension] = (MASS, LENGTH, TIME)

#: ``<custom><numeric>`` fields the transform writes: the factors from the first unscaled
#: ancestor of the model (absent = 1). ``check-scaled A B`` divides B's by A's.
SCALE_FIELDS: dict[str, str] = {"time": "equiv_scale_time", "length": "equiv_scale_length", "mass": "equiv_scale_mass"}

#: Relative tolerance below which two factors count as equal (free-joint parameters).
SAME_RTOL = 1e-12


def model_factors(mass: float, length: float, time: float) -> ScaleFactors:
    """Scale factors of a model transform from the ratios ``s_M, s_L, s_T`` (system 2 / system 1)."""
    for name, v in (("mass", mass), ("length", length), ("time", time)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InputError("<argument>", f"--{name}", v, "a positive, finite scale ratio")
    return ScaleFactors(BASE_NAMES, BASE_DIMENSIONS, (float(mass), float(length), float(time)))


def parse_gravity(text: str, key: str = "--gravity") -> float:
    """Magnitude in m/s^2 of a target gravity written with units, e.g. ``'9.81 m/s^2'``."""
    q = parse_quantity(text, file="<argument>", key=key)
    if q.dimension != ACCELERATION:
        raise InputError("<argument>", key, text, "an acceleration with units, e.g. '9.81 m/s^2' (a bare number has no unit)")
    if not q.value > 0:
        raise InputError("<argument>", key, text, "a positive gravity magnitude")
    return q.value


def resolve_factors(
    *,
    length: float | None = None,
    mass: float | None = None,
    time: float | None = None,
    gravity: float | None = None,
    model_gravity: float | None = None,
    source: str = "<argument>",
    key: str | None = None,
) -> ScaleFactors:
    """The transform fixed by exactly three independent choices.

    ``gravity`` is the target magnitude ``|g2|`` (m/s^2) and ``model_gravity`` the model's ``|g1|``.
    Gravity scales as ``L/T^2``, so it gives ``s_T = sqrt(s_L |g1| / |g2|)`` with a length ratio or
    ``s_L = s_T^2 |g2| / |g1|`` with a time ratio; length, time and gravity together are dependent
    (and leave mass free), so they are an error, as is any other count than three.
    ``key``: the mapping the choices come from in a file (e.g. ``system2.scale``); without it
    they are command-line options (``--length`` ...).
    """

    def name(choice: str) -> str:
        return f"{key}.{choice}" if key else f"--{choice}"

    where = key or "scale choices"
    given = {k: v for k, v in (("length", length), ("mass", mass), ("time", time), ("gravity", gravity)) if v is not None}
    flags = ", ".join(name(k) for k in given) or "none"
    if len(given) != 3:
        example = "{gravity: 1.62 m/s^2, length: 2, mass: 8}" if key else "--gravity '9.81 m/s^2' --length 0.5 --mass 2"
        raise InputError(source, where, flags, f"exactly three of {', '.join(name(k) for k in ('length', 'mass', 'time', 'gravity'))} (e.g. {example})")
    for k, v in given.items():
        if not (math.isfinite(v) and v > 0):
            raise InputError(source, name(k), v, "a positive, finite value")
    if gravity is None:
        return model_factors(mass, length, time)  # type: ignore[arg-type]
    if mass is None:
        raise InputError(
            source,
            where,
            flags,
            f"independent choices: gravity fixes length/time^2, so {name('length')}, {name('time')} and {name('gravity')} "
            "over-determine it and leave mass free",
        )
    if model_gravity is None or not model_gravity > 0:
        raise InputError(
            source, name("gravity"), gravity, f"a model with nonzero gravity (this model's gravity is zero: choose {name('time')} instead)"
        )
    if length is not None:
        return model_factors(mass, length, math.sqrt(length * model_gravity / gravity))
    if time is None:  # unreachable: three choices with gravity and mass leave one of length, time
        raise InputError(source, where, flags, "a length or time ratio with gravity and mass")
    return model_factors(mass, time**2 * gravity / model_gravity, time)


# --------------------------------------------------------------- coordinates
def joint_coordinate(jtype: mujoco.mjtJoint) -> Dimension | None:
    """``Q`` of a joint: a length for slide, an angle (1) for hinge and ball, ``None`` (mixed) for free."""
    if jtype == mujoco.mjtJoint.mjJNT_SLIDE:
        return LENGTH
    if jtype in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_BALL):
        return DIMENSIONLESS
    return None


def generalized_force(q: Dimension) -> Dimension:
    """``F_Q = E / Q``: force for a length coordinate, torque for an angle."""
    return ENERGY / q


def qpos_dimensions(model: mujoco.MjModel) -> list[Dimension]:
    """Dimension of every ``qpos`` entry (free-joint and slide positions are lengths)."""
    dims = [DIMENSIONLESS] * model.nq
    for j in range(model.njnt):
        adr, t = int(model.jnt_qposadr[j]), model.jnt_type[j]
        if t == mujoco.mjtJoint.mjJNT_FREE:
            dims[adr : adr + 3] = [LENGTH] * 3
        elif t == mujoco.mjtJoint.mjJNT_SLIDE:
            dims[adr] = LENGTH
    return dims


def qvel_dimensions(model: mujoco.MjModel) -> list[Dimension]:
    """Dimension of every ``qvel`` entry: ``L/T`` for translations, ``1/T`` for rotations."""
    dims = [FREQUENCY] * model.nv
    for j in range(model.njnt):
        adr, t = int(model.jnt_dofadr[j]), model.jnt_type[j]
        if t == mujoco.mjtJoint.mjJNT_FREE:
            dims[adr : adr + 3] = [VELOCITY] * 3
        elif t == mujoco.mjtJoint.mjJNT_SLIDE:
            dims[adr] = VELOCITY
    return dims


# ------------------------------------------------------------------ actuators
@dataclass(frozen=True)
class ActuatorUnits:
    """Dimensions of one actuator's signals (see the module docstring for the conventions)."""

    name: str
    length: Dimension  #: actuator length ``Q_a`` (the target's coordinate; gear dimensionless)
    ctrl: Dimension  #: what ``ctrl`` must be multiplied by the factor of
    act: Dimension | None  #: activation, or ``None`` without activation dynamics
    gear_length: bool = False  #: ``gear[3:6]`` is a length (site and free-joint transmissions)
    dampratio: bool = False  #: ``biasprm[2] > 0`` is a damping ratio (position servo), not ``-kv``

    @property
    def force(self) -> Dimension:
        return generalized_force(self.length)

    @property
    def input(self) -> Dimension:
        """What the gain multiplies: ``act`` with activation dynamics, else ``ctrl``."""
        return self.act if self.act is not None else self.ctrl

    @property
    def gain(self) -> Dimension:
        return self.force / self.input


_DYN_SUPPORTED = (mujoco.mjtDyn.mjDYN_NONE, mujoco.mjtDyn.mjDYN_INTEGRATOR, mujoco.mjtDyn.mjDYN_FILTER, mujoco.mjtDyn.mjDYN_FILTEREXACT)
_GAIN_SUPPORTED = (mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtGain.mjGAIN_AFFINE)
_BIAS_SUPPORTED = (mujoco.mjtBias.mjBIAS_NONE, mujoco.mjtBias.mjBIAS_AFFINE)
_INPUT_POS, _INPUT_VEL, _INPUT_PRESSURE = (
    int(mujoco.mjtCtrlInput.mjINPUT_POS),
    int(mujoco.mjtCtrlInput.mjINPUT_VEL),
    int(mujoco.mjtCtrlInput.mjINPUT_PRESSURE),
)


def _is_position_servo(act: mujoco.MjsActuator) -> bool:
    g, b = act.gainprm, act.biasprm
    return act.gaintype == mujoco.mjtGain.mjGAIN_FIXED and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE and g[0] != 0 and g[0] == -b[1]


def actuator_units(act: mujoco.MjsActuator, q: Dimension, gear_length: bool, label: str, problems: list[str]) -> ActuatorUnits:
    """Dimensions of an actuator acting on a target with coordinate ``q``; unsupported types go to ``problems``."""
    name = act.name or label
    for kind, value, supported in (
        ("dyntype", act.dyntype, _DYN_SUPPORTED),
        ("gaintype", act.gaintype, _GAIN_SUPPORTED),
        ("biastype", act.biastype, _BIAS_SUPPORTED),
    ):
        if value not in supported:
            problems.append(
                f"{label}: {kind} {value.name.split('_', 1)[1].lower()} (only none/integrator/filter dynamics, fixed/affine gain and bias)"
            )
    force = generalized_force(q)
    spec_in = int(act.ctrlspec)
    dyn = act.dyntype
    integrates = dyn == mujoco.mjtDyn.mjDYN_INTEGRATOR
    has_act = dyn != mujoco.mjtDyn.mjDYN_NONE
    servo = _is_position_servo(act)
    if spec_in in (_INPUT_POS, _INPUT_VEL, _INPUT_PRESSURE):
        ctrl = {_INPUT_POS: q, _INPUT_VEL: q / TIME, _INPUT_PRESSURE: force / LENGTH**2}[spec_in]
        u = ctrl * TIME if integrates else ctrl
    elif spec_in == 0:
        g, b = act.gainprm, act.biasprm
        if servo:
            u = q
        elif (
            act.gaintype == mujoco.mjtGain.mjGAIN_FIXED
            and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE
            and b[1] == 0
            and g[0] != 0
            and g[0] == -b[2]
        ):
            u = q / TIME
        elif act.gaintype == mujoco.mjtGain.mjGAIN_AFFINE:
            u = DIMENSIONLESS
        else:
            u = force
        ctrl = u / TIME if integrates else u
    else:
        problems.append(f"{label}: input signature {spec_in} (pid/dcmotor/so3 inputs are not supported)")
        ctrl = u = force
    return ActuatorUnits(
        name=name,
        length=q,
        ctrl=ctrl,
        act=u if has_act else None,
        gear_length=gear_length,
        dampratio=servo and act.biasprm[2] > 0,
    )


# ------------------------------------------------------------------ sensors
_S = mujoco.mjtSensor
SENSOR_DIMENSIONS: dict[mujoco.mjtSensor, Dimension] = {
    _S.mjSENS_TOUCH: FORCE,
    _S.mjSENS_ACCELEROMETER: ACCELERATION,
    _S.mjSENS_VELOCIMETER: VELOCITY,
    _S.mjSENS_GYRO: FREQUENCY,
    _S.mjSENS_FORCE: FORCE,
    _S.mjSENS_TORQUE: TORQUE,
    _S.mjSENS_RANGEFINDER: LENGTH,
    _S.mjSENS_CAMPROJECTION: DIMENSIONLESS,
    _S.mjSENS_BALLQUAT: DIMENSIONLESS,
    _S.mjSENS_BALLANGVEL: FREQUENCY,
    _S.mjSENS_FRAMEPOS: LENGTH,
    _S.mjSENS_FRAMEQUAT: DIMENSIONLESS,
    _S.mjSENS_FRAMEXAXIS: DIMENSIONLESS,
    _S.mjSENS_FRAMEYAXIS: DIMENSIONLESS,
    _S.mjSENS_FRAMEZAXIS: DIMENSIONLESS,
    _S.mjSENS_FRAMELINVEL: VELOCITY,
    _S.mjSENS_FRAMEANGVEL: FREQUENCY,
    _S.mjSENS_FRAMELINACC: ACCELERATION,
    _S.mjSENS_FRAMEANGACC: FREQUENCY**2,
    _S.mjSENS_SUBTREECOM: LENGTH,
    _S.mjSENS_SUBTREELINVEL: VELOCITY,
    _S.mjSENS_SUBTREEANGMOM: ANGULAR_MOMENTUM,
    _S.mjSENS_GEOMDIST: LENGTH,
    _S.mjSENS_GEOMNORMAL: DIMENSIONLESS,
    _S.mjSENS_GEOMFROMTO: LENGTH,
    _S.mjSENS_E_POTENTIAL: ENERGY,
    _S.mjSENS_E_KINETIC: ENERGY,
    _S.mjSENS_CLOCK: TIME,
}
#: Sensors of a joint's, tendon's or actuator's coordinate ``Q``: (power of Q, power of T, force?).
SENSOR_COORDINATES: dict[mujoco.mjtSensor, tuple[str, str]] = {
    _S.mjSENS_JOINTPOS: ("joint", "pos"),
    _S.mjSENS_JOINTVEL: ("joint", "vel"),
    _S.mjSENS_JOINTACTFRC: ("joint", "frc"),
    _S.mjSENS_JOINTLIMITPOS: ("joint", "pos"),
    _S.mjSENS_JOINTLIMITVEL: ("joint", "vel"),
    _S.mjSENS_JOINTLIMITFRC: ("joint", "frc"),
    _S.mjSENS_TENDONPOS: ("tendon", "pos"),
    _S.mjSENS_TENDONVEL: ("tendon", "vel"),
    _S.mjSENS_TENDONACTFRC: ("tendon", "frc"),
    _S.mjSENS_TENDONLIMITPOS: ("tendon", "pos"),
    _S.mjSENS_TENDONLIMITVEL: ("tendon", "vel"),
    _S.mjSENS_TENDONLIMITFRC: ("tendon", "frc"),
    _S.mjSENS_ACTUATORPOS: ("actuator", "pos"),
    _S.mjSENS_ACTUATORVEL: ("actuator", "vel"),
    _S.mjSENS_ACTUATORFRC: ("actuator", "frc"),
}
