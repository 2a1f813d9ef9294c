"""`equiv-bench scale` / `check-scaled`: the similitude transform of MJCF models (issue 7).

Figures measured (1000 steps, zero controls, mass x2.5, length x0.4, gravity 1.62 m/s^2) are in
docs/scaling_models.md; the contact tests print theirs (run with ``-s``).
"""

from __future__ import annotations

import json
import warnings
from dataclasses import replace
from pathlib import Path

import dm_control
import mujoco
import numpy as np
import pytest

from equiv_bench import mjcf as ms
from equiv_bench.cli import main
from equiv_bench.errors import InputError, OutputExistsError
from equiv_bench.mjcf.check import EPS, ROUNDING_MARGIN, CheckResult
from equiv_bench.mjcf.elements import Pristine, Scaler
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.scaling import ScaleFactors
from equiv_bench.similitude.units import ACCELERATION, DIMENSIONLESS, LENGTH, TORQUE

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
SUITE = Path(dm_control.__file__).parent / "suite"
TESTDATA = Path(mujoco.__file__).parent / "testdata"

#: The usual case: another gravity plus a length and a mass scale (none a power of two, so
#: rounding is not exact and the check is not trivially bitwise).
CHOICE = {"mass": 2.5, "length": 0.4, "gravity": 1.62}

#: Every kind of element the transform handles, contact-free: slide/hinge/ball/free joints,
#: polynomial stiffness, springdamper, fullinertia, fixed and spatial tendons, a joint equality,
#: motor/position/velocity/intvelocity/filter/cylinder(site)/damper actuators, sensors with
#: noise and cutoff, wind and fluid, and a keyframe with qpos, qvel, ctrl and act.
FEATURES_XML = """
<mujoco model="features">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" wind="0.3 0 0" density="1.2" viscosity="1e-5"/>
  <default>
    <joint damping="0.05" armature="0.01"/>
    <geom contype="0" conaffinity="0" density="500"/>
    <default class="slider">
      <joint type="slide" damping="0.5" stiffness="2 0 0.3" springref="0.1" range="-0.5 0.5"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <camera name="cam" pos="0 -3 1" xyaxes="1 0 0 0 0.3 1"/>
    <body name="cart" pos="0 0 1">
      <joint name="slide" class="slider" axis="1 0 0"/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <site name="s_cart" pos="0.2 0 0"/>
      <body name="pole">
        <joint name="hinge" axis="0 1 0" range="-120 120" springdamper="0.5 0.7"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.6" size="0.03"/>
        <site name="s_tip" pos="0 0 0.6"/>
        <body name="ball" pos="0 0 0.6">
          <joint name="ball" type="ball" damping="0.02"/>
          <geom type="ellipsoid" size="0.05 0.06 0.07" pos="0 0 0.1" fluidshape="ellipsoid"/>
        </body>
      </body>
    </body>
    <body name="free" pos="1 0 2">
      <freejoint/>
      <geom type="cylinder" size="0.1 0.05" mass="0.7"/>
      <site name="s_free"/>
    </body>
    <body name="follower" pos="-1 0 1">
      <joint name="follower" axis="0 1 0"/>
      <geom type="box" size="0.05 0.05 0.3" pos="0 0 -0.3"/>
      <inertial pos="0 0 -0.3" mass="0.4" fullinertia="0.01 0.012 0.003 0.0001 0 0"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="spring" stiffness="3" damping="0.1" springlength="0.5">
      <site site="s_cart"/>
      <site site="s_tip"/>
    </spatial>
    <fixed name="coupling" stiffness="0.2">
      <joint joint="hinge" coef="1"/>
      <joint joint="follower" coef="-0.5"/>
    </fixed>
  </tendon>
  <equality>
    <joint joint1="follower" joint2="hinge" polycoef="0 0.5 0.1 0 0" solref="0.05 1"/>
  </equality>
  <actuator>
    <motor name="push" joint="slide" gear="2" ctrlrange="-3 3"/>
    <position name="servo" joint="hinge" kp="5" kv="0.2"/>
    <velocity name="vel" tendon="spring" kv="0.5"/>
    <intvelocity name="intv" joint="follower" kp="2" actrange="-1 1"/>
    <general name="filt" joint="slide" dyntype="filter" dynprm="0.05" gainprm="1.5"/>
    <cylinder name="cyl" site="s_free" gear="0 0 1 0 0 0" area="0.01" timeconst="0.1"/>
    <damper name="damp" joint="follower" kv="0.3" ctrlrange="0 1"/>
  </actuator>
  <sensor>
    <jointpos joint="slide" noise="0.001"/>
    <framelinvel objtype="site" objname="s_tip" cutoff="5"/>
    <actuatorfrc actuator="servo" noise="0.01"/>
  </sensor>
  <keyframe>
    <key name="start" time="0.5" qpos="0.1 0.3 1 0 0 0 1 0 2 1 0 0 0 0.05"
         qvel="0.2 -0.1 0.1 0.2 0.3 0.1 0 0 0.2 0.3 0.1 0.05" ctrl="0.5 0.2 0.1 0.1 0.3 100 0.5" act="0.02 0.1 0"/>
  </keyframe>
</mujoco>
"""


@pytest.fixture(autouse=True)
def _quiet() -> None:
    warnings.simplefilter("ignore")  # settotalmass deprecation in dm_control's cheetah


@pytest.fixture(scope="module")
def features(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("features") / "features.xml"
    path.write_text(FEATURES_XML)
    return path


def run(capsys: pytest.CaptureFixture[str], *argv: object) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def compiled(path: Path) -> mujoco.MjModel:
    return ms.load_spec(path).compile()


def factors_for(path: Path, choice: dict[str, float]) -> ScaleFactors:
    return ms.resolve_factors(**choice, model_gravity=ms.model_gravity(ms.load_spec(path)))


def scaled_pair(path: Path, out: Path, choice: dict[str, float]) -> tuple[mujoco.MjModel, mujoco.MjModel, ScaleFactors]:
    report = ms.scale_file(path, out, **choice)
    return compiled(path), compiled(out), report.factors


def deviation(
    path: Path, out: Path, choice: dict[str, float], *, solver_tols: tuple[float | None, ...] = (None,), **kw: object
) -> list[ms.CheckResult]:
    """Scale once; check 1000 steps for each solver tolerance (None: the model's own)."""
    m1, m2, f = scaled_pair(path, out, choice)
    units = ms.spec_actuator_units(ms.load_spec(path))
    results = []
    for tol in solver_tols:
        if tol is not None:
            m1.opt.tolerance = m2.opt.tolerance = tol
        results.append(ms.check_scaled(m1, m2, units, f, steps=1000, **kw))  # type: ignore[arg-type]
    return results


def float_fields(m: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Every numeric array of a compiled model (names and the custom numeric fields left out)."""
    out: dict[str, np.ndarray] = {}
    for a in dir(m):
        if a.startswith(("_", "numeric", "name", "text")):
            continue
        v = getattr(m, a)
        if isinstance(v, np.ndarray) and v.dtype.kind in "fiu":
            out[a] = np.array(v)
    for part in ("opt", "stat"):
        o = getattr(m, part)
        for a in dir(o):
            v = getattr(o, a)
            if not a.startswith("_") and isinstance(v, (int, float, np.ndarray)):
                out[f"{part}.{a}"] = np.atleast_1d(np.asarray(v, dtype=float))
    return out


def relative(a: np.ndarray, b: np.ndarray) -> float:
    scale = float(np.max(np.abs(b))) if b.size else 0.0
    return float(np.max(np.abs(a - b))) / scale if scale > 0 else float(np.max(np.abs(a), initial=0.0))


# ------------------------------------------------------------------ factors
def test_factors_from_gravity_and_length() -> None:
    f = ms.resolve_factors(length=0.4, mass=2.5, gravity=9.81, model_gravity=1.62)
    assert f.time == pytest.approx((0.4 * 1.62 / 9.81) ** 0.5, rel=1e-15)
    assert f.factor(ACCELERATION) == pytest.approx(9.81 / 1.62, rel=1e-14)
    g = ms.resolve_factors(time=f.time, mass=2.5, gravity=9.81, model_gravity=1.62)
    assert g.length == pytest.approx(0.4, rel=1e-14)
    assert f.torque == pytest.approx(2.5 * 0.4**2 / f.time**2, rel=1e-14)


def test_scale_prints_and_writes_factors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out, js = tmp_path / "earth.xml", tmp_path / "factors.json"
    rc, text, err = run(
        capsys, "scale", MODELS / "rigid_arm_moon.xml", "-o", out, "--gravity", "9.81 m/s^2", "--length", 0.25, "--mass", 0.02, "--json", js
    )
    assert rc == 0 and not err
    for word in ("time", "length", "mass", "force", "torque", "control motor1", "wrote"):
        assert word in text
    data = json.loads(js.read_text())
    f = data["system2_over_system1"]
    assert f["length"] == pytest.approx(0.25) and f["mass"] == pytest.approx(0.02)
    assert f["time"] == pytest.approx((0.25 * 1.64 / 9.81) ** 0.5, rel=1e-14)
    assert f["control"] == pytest.approx(f["torque"], rel=1e-15)  # motors with gear 1: ctrl is a torque
    assert [c["dimension"] for c in data["controls"]] == [str(TORQUE)] * 2
    m = mujoco.MjModel.from_xml_path(str(out))
    assert np.linalg.norm(m.opt.gravity) == 9.81  # the requested magnitude, exactly
    assert ms.read_scale_fields(m) == pytest.approx((0.02, 0.25, f["time"]), rel=1e-15)


def test_control_dimensions(features: Path) -> None:
    """ctrl carries what it commands: force, angle (servo), velocity, pressure, or nothing (damper)."""
    units = {u.name: u for u in ms.spec_actuator_units(ms.load_spec(features))}
    assert str(units["push"].ctrl) == "M L T^-2" and units["push"].length == LENGTH
    assert units["servo"].ctrl == DIMENSIONLESS and str(units["servo"].gain) == "M L^2 T^-2"
    assert str(units["vel"].ctrl) == "L T^-1"
    assert str(units["intv"].ctrl) == "T^-1" and units["intv"].act == DIMENSIONLESS
    assert str(units["cyl"].ctrl) == "M L^-1 T^-2" and str(units["cyl"].gain) == "L^2"
    assert units["damp"].ctrl == DIMENSIONLESS


# -------------------------------------------------------------- round trip
ROUND_TRIP = [
    MODELS / "rigid_arm_moon.xml",
    MODELS / "flexible_link_moon.xml",
    SUITE / "cheetah.xml",
    SUITE / "manipulator.xml",
    SUITE / "fish.xml",
    SUITE / "quadruped.xml",
    TESTDATA / "msh.xml",
]


@pytest.mark.parametrize("path", [*ROUND_TRIP, "features"], ids=lambda p: Path(str(p)).stem)
def test_round_trip_returns_original_fields(path: Path | str, features: Path, tmp_path: Path) -> None:
    """Scale, then scale by the inverse: every compiled field is back to 1e-12 (float32 fields 1e-6)."""
    src = features if path == "features" else Path(path)
    a, b = tmp_path / "a.xml", tmp_path / "b.xml"
    f = ms.scale_file(src, a, mass=2.5, length=0.4, time=0.37).factors
    assert f.ratios == (2.5, 0.4, 0.37)
    ms.scale_file(a, b, mass=1 / 2.5, length=1 / 0.4, time=1 / 0.37)
    f0, f2 = float_fields(compiled(src)), float_fields(compiled(b))
    assert f0.keys() == f2.keys()
    bad = {}
    for k, v in f0.items():
        assert v.shape == f2[k].shape, k
        tol = 1e-6 if v.dtype == np.float32 else 1e-12
        if v.size and relative(f2[k], v) > tol:
            bad[k] = relative(f2[k], v)
    assert not bad
    assert ms.read_scale_fields(compiled(b)) == pytest.approx((1, 1, 1), rel=1e-15)


def test_scaled_fields_follow_their_dimensions(tmp_path: Path) -> None:
    """Cheetah: slide and hinge dofs scale differently; ctrl ranges are torques; friction (1, L, L)."""
    m1, m2, f = scaled_pair(SUITE / "cheetah.xml", tmp_path / "c.xml", CHOICE)
    sM, sL, sT = f.ratios
    slide = m1.jnt_type[m1.dof_jntid] == mujoco.mjtJoint.mjJNT_SLIDE
    torque = sM * sL**2 / sT**2
    np.testing.assert_allclose(m2.body_mass, m1.body_mass * sM, rtol=1e-13)
    np.testing.assert_allclose(m2.dof_damping, m1.dof_damping * np.where(slide, sM / sT, sM * sL**2 / sT), rtol=1e-13)
    np.testing.assert_allclose(m2.dof_armature, m1.dof_armature * np.where(slide, sM, sM * sL**2), rtol=1e-13)
    np.testing.assert_allclose(m2.jnt_stiffness, m1.jnt_stiffness * torque, rtol=1e-13)
    np.testing.assert_allclose(m2.actuator_ctrlrange, m1.actuator_ctrlrange * torque, rtol=1e-13)
    np.testing.assert_array_equal(m2.actuator_gear, m1.actuator_gear)
    np.testing.assert_array_equal(m2.jnt_range, m1.jnt_range)  # hinge ranges are angles
    np.testing.assert_allclose(m2.geom_friction, m1.geom_friction * [1, sL, sL], rtol=1e-13)
    np.testing.assert_allclose(m2.geom_solref[:, 0], m1.geom_solref[:, 0] * sT, rtol=1e-13)
    np.testing.assert_allclose(m2.geom_solimp[:, 2], m1.geom_solimp[:, 2] * sL, rtol=1e-13)
    assert m2.opt.timestep == pytest.approx(m1.opt.timestep * sT, rel=1e-15)


# -------------------------------------------------------------- simulation
CONTACT_FREE = [
    (MODELS / "rigid_arm_moon.xml", CHOICE),
    (MODELS / "flexible_link_moon.xml", CHOICE),
    (SUITE / "pendulum.xml", CHOICE),
    (SUITE / "acrobot.xml", CHOICE),
    (SUITE / "cartpole.xml", CHOICE),
    (SUITE / "point_mass.xml", CHOICE),
    (SUITE / "swimmer.xml", {"mass": 2.5, "length": 0.4, "time": 0.37}),  # viscous fluid, no gravity
    (SUITE / "fish.xml", {"mass": 2.5, "length": 0.4, "time": 0.37}),  # free joint, tendon servos, fluid
]


@pytest.mark.parametrize(("path", "choice"), CONTACT_FREE, ids=lambda p: Path(str(p)).stem if isinstance(p, Path) else "")
def test_contact_free_models_agree(path: Path, choice: dict[str, float], tmp_path: Path) -> None:
    """1000 steps from a perturbed state with random controls: max nondimensional deviation < 1e-8.

    The inputs are gentle enough to keep cartpole's cart off the ends of its rail: a joint limit
    is a constraint, solved like a contact (see test_contact_models_figure)."""
    m1 = compiled(path)
    units = ms.spec_actuator_units(ms.load_spec(path))
    controls = 0.2 * ms.random_controls(m1, units, 1000, seed=7) if m1.nu else None
    (r,) = deviation(path, tmp_path / "out.xml", choice, perturb=0.01, seed=3, controls=controls)
    print(f"{path.stem}: {r.max_deviation:.2e} ({r.worst})")
    assert r.max_contacts == 0 and r.max_constraints == 0
    assert r.max_deviation < 1e-8 and r.equivalent


def test_every_feature_keyframe_and_controls(features: Path, tmp_path: Path) -> None:
    """The keyframe maps to the same nondimensional state, and the runs agree with random controls."""
    m1 = compiled(features)
    units = ms.spec_actuator_units(ms.load_spec(features))
    (r,) = deviation(features, tmp_path / "out.xml", CHOICE, key=0, controls=ms.random_controls(m1, units, 1000, seed=1))
    assert r.initial_deviation < 1e-14  # qpos0/keyframe of model 2 = model 1's mapped
    assert r.max_deviation < 1e-8


#: (model, bound on the default-solver figure). Measured: hopper 1.8e-9, cheetah 8e-13,
#: manipulator 4.4e-8, stacker 4.9e-9, walker 1.0e-3 (see docs/scaling_models.md).
CONTACT = [("hopper", 1e-6), ("cheetah", 1e-6), ("manipulator", 1e-6), ("stacker", 1e-6), ("walker", 1e-2)]


@pytest.mark.parametrize(("name", "bound"), CONTACT)
def test_contact_models_figure(name: str, bound: float, tmp_path: Path) -> None:
    """With contacts, MuJoCo's solver stops on a dimensional test (docs/scaling_models.md): the
    figure depends on the model (a falling walker amplifies it to 1e-3); solved to convergence
    (tolerance 0) both models agree to rounding, which shows the transform itself is exact."""
    path = SUITE / f"{name}.xml"
    default, converged = deviation(path, tmp_path / "a.xml", CHOICE, solver_tols=(None, 0.0))
    print(f"{name}: {default.max_contacts} contacts, default solver {default.max_deviation:.2e}, tolerance 0 {converged.max_deviation:.2e}")
    assert default.max_contacts > 0
    assert default.max_deviation < bound
    assert converged.max_deviation < 1e-8


# ------------------------------------------------------ the designed arm
def test_scaled_moon_arm_is_the_designed_earth_arm(tmp_path: Path) -> None:
    """`scale` with the design's factors compiles to the fields of models/rigid_arm_earth.xml."""
    design = load_design(ROOT / "experiments" / "designs" / "rigid_arm_earth.yaml")
    out = tmp_path / "earth.xml"
    ms.scale_file(
        MODELS / "rigid_arm_moon.xml", out, length=design.scales.length, mass=design.scales.mass, gravity=design.system2.value("g")
    )
    a, b = compiled(out), compiled(MODELS / "rigid_arm_earth.xml")
    assert design.scales.time == pytest.approx(ms.read_scale_fields(a)[2], rel=1e-12)
    for name in (
        "body_mass",
        "body_inertia",
        "body_pos",
        "body_ipos",
        "body_iquat",
        "dof_armature",
        "dof_damping",
        "jnt_axis",
        "geom_size",
        "geom_pos",
        "geom_quat",
        "site_pos",
        "site_size",
        "cam_pos",
        "light_pos",
        "actuator_gear",
        "actuator_gainprm",
        "actuator_biasprm",
        "actuator_ctrlrange",
    ):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert relative(x, y) < 1e-9, name
    assert a.opt.timestep == pytest.approx(b.opt.timestep, rel=1e-9)
    np.testing.assert_allclose(a.opt.gravity, b.opt.gravity, rtol=1e-12)
    omega = mujoco.mj_name2id(a, mujoco.mjtObj.mjOBJ_NUMERIC, "equiv_Omega")
    assert a.numeric_data[a.numeric_adr[omega]] == pytest.approx(b.numeric_data[0], rel=1e-12)


# -------------------------------------------------------------- check CLI
def test_check_scaled_cli(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out, u = tmp_path / "a.xml", tmp_path / "u.npy"
    assert run(capsys, "scale", SUITE / "acrobot.xml", "-o", out, "--gravity", "1.62 m/s^2", "--length", 0.4, "--mass", 2.5)[0] == 0
    rc, text, _ = run(capsys, "check-scaled", SUITE / "acrobot.xml", out)
    assert rc == 0 and "equivalent" in text and "NOT" not in text
    np.save(u, np.sin(np.linspace(0, 20, 1000))[:, None])
    rc, text, _ = run(capsys, "check-scaled", SUITE / "acrobot.xml", out, "--controls", u, "--perturb", 0.1, "--json")
    data = json.loads(text)
    assert rc == 0 and data["verdict"] == "equivalent" and data["max_nondimensional_deviation"] < 1e-8
    # explicit factors give the same answer as the ones read from the file
    rc, text, _ = run(
        capsys, "check-scaled", SUITE / "acrobot.xml", out, "--gravity", "1.62 m/s^2", "--length", 0.4, "--mass", 2.5, "--json"
    )
    assert rc == 0 and json.loads(text)["factors"]["time"] == pytest.approx(data["factors"]["time"], rel=1e-15)


def test_negative_control_wrong_mass_on_one_body(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """A model scaled with a wrong mass scale on one body is reported as not equivalent."""
    good, bad = tmp_path / "good.xml", tmp_path / "bad.xml"
    ms.scale_file(SUITE / "acrobot.xml", good, **CHOICE)
    spec = ms.load_spec(good)
    spec.body("lower_arm").first_geom().mass *= 1.5  # acrobot's geoms set the masses
    bad.write_text(ms.scaled_xml(spec))
    rc, text, _ = run(capsys, "check-scaled", SUITE / "acrobot.xml", bad, "--perturb", 0.1, "--json")
    data = json.loads(text)
    assert rc == 1 and data["verdict"] == "not equivalent"
    assert data["max_nondimensional_deviation"] > 1e-3
    rc, text, _ = run(capsys, "check-scaled", SUITE / "acrobot.xml", good, "--perturb", 0.1)
    assert rc == 0


def test_negative_control_wrong_gravity(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "p.xml"
    ms.scale_file(SUITE / "pendulum.xml", out, **CHOICE)
    rc, text, _ = run(
        capsys, "check-scaled", SUITE / "pendulum.xml", out, "--gravity", "1.7 m/s^2", "--length", 0.4, "--mass", 2.5, "--perturb", 0.2
    )
    assert rc == 1 and "NOT equivalent" in text


# ------------------------------------------- a sensitive arm (tried as a new user would)
#: Three hinges in degrees, position servos whose ctrlrange (+-170, uniform random controls) swings
#: the arm through hundreds of nondimensional units, damping, armature, friction loss on the elbow,
#: joint limits and one link's mass from its density: chaotic enough that model 1 alone amplifies a
#: 1e-12 perturbation about 1e11-fold over 1000 steps.
ARM3_XML = """
<mujoco model="arm3">
  <compiler angle="degree"/>
  <option timestep="0.001"/>
  <worldbody>
    <body name="upper" pos="0 0 0.5">
      <joint name="shoulder" axis="0 0 1" damping="0.5" armature="0.01" range="-150 150" limited="true"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.04" density="1000"/>
      <body name="fore" pos="0.3 0 0">
        <joint name="elbow" axis="0 1 0" damping="0.3" armature="0.01" frictionloss="0.2" range="-120 120" limited="true"/>
        <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.03" mass="1.2"/>
        <body name="hand" pos="0.25 0 0">
          <joint name="wrist" axis="0 1 0" damping="0.1" armature="0.005" range="-90 90" limited="true"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="shoulder" kp="20" ctrlrange="-170 170"/>
    <position joint="elbow" kp="10" ctrlrange="-170 170"/>
    <position joint="wrist" kp="10" ctrlrange="-170 170"/>
  </actuator>
</mujoco>
"""


def _check_json(capsys: pytest.CaptureFixture[str], *argv: object) -> dict:
    rc, text, _ = run(capsys, "check-scaled", *argv, "--json")
    data = json.loads(text)
    assert rc == (0 if data["verdict"] == "equivalent" else 1)
    return data


@pytest.mark.parametrize(
    "flags",
    [
        ["--length", 0.5, "--mass", 0.25, "--time", 0.51],  # the trial's transform (0.5 would be exact bit for bit)
        ["--gravity", "1.62 m/s^2", "--length", 0.4, "--mass", 2.5],
        ["--length", 2, "--mass", 8, "--time", 1.3],
    ],
)
def test_correct_scale_of_a_sensitive_arm_is_sensitive_dynamics(capsys: pytest.CaptureFixture[str], tmp_path: Path, flags: list) -> None:
    """A correct scale of a chaotic arm with a large state is "sensitive dynamics", never "not a scaled copy".

    The deviation (about 1e-2) follows eps x the state's size (about 800) x model 1's own
    amplification step by step (measured: at most 5x it; the bound is ROUNDING_MARGIN = 100x).
    Before the test became scale-aware it compared with 100 eps x the amplification, ignored the
    state's size, and blamed the scale.
    """
    arm, out = tmp_path / "arm3.xml", tmp_path / "arm3_n.xml"
    arm.write_text(ARM3_XML)
    assert run(capsys, "scale", arm, "-o", out, *flags)[0] == 0
    data = _check_json(capsys, arm, out)
    assert data["verdict"] == "not equivalent" and data["sensitive_dynamics"], data["explanation"]
    assert "sensitive" in data["explanation"] and "not a scaled copy" not in data["explanation"]
    assert data["state_size"] > 100 and data["amplification_of_1e-12"] > 1e6  # the case the check got wrong
    assert data["rounding_ratio"] <= ROUNDING_MARGIN


@pytest.mark.parametrize(
    ("element", "name", "field", "factor"),
    [
        ("joint", "elbow", "damping", 1.1),  # the trial's negative control: one damping 10% off
        ("joint", "wrist", "armature", 1.01),
        ("joint", "elbow", "frictionloss", 1.1),
        ("geom", "hand", "mass", 1.001),
    ],
)
def test_wrong_field_of_a_sensitive_arm_is_not_a_scaled_copy(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, element: str, name: str, field: str, factor: float
) -> None:
    """Negative control: one field of the correctly scaled arm off by 0.1% .. 10% is "not a scaled copy"
    (its deviation is 1e10 times and more what amplified rounding explains), however sensitive the arm."""
    arm, out, bad = tmp_path / "arm3.xml", tmp_path / "arm3_n.xml", tmp_path / "arm3_bad.xml"
    arm.write_text(ARM3_XML)
    ms.scale_file(arm, out, length=0.5, mass=0.25, time=0.51)
    spec = ms.load_spec(out)
    target = spec.joint(name) if element == "joint" else spec.body(name).first_geom()
    value = getattr(target, field)  # a float, or an array (a joint's polynomial damping) whose first entry is the linear one
    setattr(target, field, value * factor if np.ndim(value) == 0 else np.concatenate(([value[0] * factor], value[1:])))
    bad.write_text(ms.scaled_xml(spec))
    data = _check_json(capsys, arm, bad)
    assert data["verdict"] == "not equivalent" and not data["sensitive_dynamics"], data["explanation"]
    assert data["rounding_ratio"] > 1e6 and "not a scaled copy" in data["explanation"]


@pytest.mark.parametrize("amplification", [1.0, 1e3])
def test_rounding_is_one_rounding_per_step_amplified(amplification: float) -> None:
    """Closed form of CheckResult.rounding: with model 1 amplifying nothing, ``k eps |x|`` after k steps
    (a rounding of the state per step); with a constant amplification A from step 1, ``eps |x| k``
    again (each step's rounding is amplified by A_k/A_j = 1); a probe that grows shows as A_k."""
    steps, size, probe = 50, 300.0, 1e-12 * 300.0
    growth = np.full(steps, probe * amplification)
    result = CheckResult(
        steps, 0.0, 0.0, "", 0, 1e-8, ms.model_factors(1, 1, 1), ms.model_factors(1, 1, 1), 0,
        deviation=np.zeros(steps), growth=growth, size=np.full(steps, size), probe=probe,
    )  # fmt: skip
    k = np.arange(1, steps + 1)
    np.testing.assert_allclose(result.rounding, EPS * size * k, rtol=1e-12)
    grows = replace(result, growth=probe * np.geomspace(1, 1e6, steps))
    amp = np.geomspace(1, 1e6, steps)
    np.testing.assert_allclose(grows.rounding, EPS * size * amp * np.cumsum(1 / amp), rtol=1e-12)
    assert grows.amplification == pytest.approx(1e6, rel=1e-12)


# -------------------------------------------------------------- bad input
def one_line_error(capsys: pytest.CaptureFixture[str], *argv: object) -> str:
    rc, _, err = run(capsys, *argv)
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("equiv-bench: error: ")
    return err


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--length", "0.5", "--mass", "2"], ["exactly three", "--length, --mass"]),
        (["--length", "0.5", "--mass", "2", "--time", "1", "--gravity", "9.81 m/s^2"], ["exactly three"]),
        (["--length", "0.5", "--time", "2", "--gravity", "9.81 m/s^2"], ["over-determine"]),
        (["--length", "0.5", "--mass", "2", "--gravity", "9.81"], ["acceleration with units"]),
        (["--length", "-1", "--mass", "2", "--time", "1"], ["--length"]),
        (["--length", "x", "--mass", "2", "--time", "1"], ["a number"]),
    ],
)
def test_bad_choices(capsys: pytest.CaptureFixture[str], tmp_path: Path, flags: list[str], words: list[str]) -> None:
    err = one_line_error(capsys, "scale", SUITE / "pendulum.xml", "-o", tmp_path / "o.xml", *flags)
    for w in words:
        assert w in err
    assert not (tmp_path / "o.xml").exists()


def test_gravity_for_a_model_without_gravity(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    src = tmp_path / "space.xml"
    src.write_text('<mujoco><option gravity="0 0 0"/><worldbody><body><freejoint/><geom size=".1"/></body></worldbody></mujoco>')
    err = one_line_error(capsys, "scale", src, "-o", tmp_path / "o.xml", "--gravity", "9.81 m/s^2", "--length", 2, "--mass", 1)
    assert "gravity is zero" in err


def test_unscalable_model_lists_everything(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    src = tmp_path / "odd.xml"
    src.write_text(
        """<mujoco><worldbody><body><joint name="j"/><geom size=".1" user="7"/>
        <body pos="0 0 1"><joint name="k"/><geom size=".1"/></body></body></worldbody>
        <tendon><fixed name="t"><joint joint="j" coef="1"/></fixed></tendon>
        <actuator><muscle name="mus" tendon="t" lengthrange="0.5 1.5" force="10"/></actuator>
        <custom><numeric name="my_gain" data="3"/></custom></mujoco>"""
    )
    err = one_line_error(capsys, "scale", src, "-o", tmp_path / "o.xml", "--length", 2, "--mass", 1, "--time", 1)
    for w in ("user data", "actuator 'mus'", "muscle", "numeric 'my_gain'", "--numeric my_gain=UNIT"):
        assert w in err
    assert not (tmp_path / "o.xml").exists()
    # the unknown field is fine once its dimension is given
    rc, _, _ = run(
        capsys,
        "scale",
        SUITE / "pendulum.xml",
        "-o",
        tmp_path / "p.xml",
        "--length",
        2,
        "--mass",
        1,
        "--time",
        1,
        "--numeric",
        "my_gain=N*m",
    )
    assert rc == 0


def test_unknown_attribute_is_an_error() -> None:
    """An attribute that is neither scaled nor known to be dimensionless, set away from its default."""
    spec = ms.load_spec(SUITE / "pendulum.xml")
    geom = spec.geoms[0]
    geom.priority = 3
    sc = Scaler(ms.model_factors(1, 2, 1))
    kept_without_priority = {"quat", "alt", "type", "contype", "conaffinity", "condim", "solmix", "group", "rgba", "material"}
    sc.leftovers(
        "geom 'g'",
        geom,
        kept_without_priority | {"pos", "size", "fromto", "mass", "density", "friction", "margin", "gap"},
        Pristine().geom,
    )
    assert any("priority = 3" in p for p in sc.problems)


def test_plugin_and_flex_are_errors(tmp_path: Path) -> None:
    src = tmp_path / "cloth.xml"
    src.write_text(
        """<mujoco><worldbody><body name="b"><freejoint/><geom size=".1"/></body>
        <flexcomp name="rope" type="grid" count="4 1 1" spacing=".1 .1 .1" dim="1"><edge equality="true"/></flexcomp>
        </worldbody></mujoco>"""
    )
    with pytest.raises(InputError, match="flex 'rope'"):
        ms.scale_spec(ms.load_spec(src), ms.model_factors(1, 2, 1))


def test_existing_output_needs_force(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "o.xml"
    out.write_text("keep")
    err = one_line_error(capsys, "scale", SUITE / "pendulum.xml", "-o", out, "--length", 2, "--mass", 1, "--time", 1)
    assert "--force" in err and out.read_text() == "keep"
    with pytest.raises(OutputExistsError):
        ms.scale_file(SUITE / "pendulum.xml", out, length=2, mass=1, time=1)
    rc, _, _ = run(capsys, "scale", SUITE / "pendulum.xml", "-o", out, "--length", 2, "--mass", 1, "--time", 1, "--force")
    assert rc == 0 and out.read_text().startswith("<mujoco")


def test_check_scaled_bad_inputs(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out, u = tmp_path / "o.xml", tmp_path / "u.npy"
    one_line_error(capsys, "check-scaled", SUITE / "pendulum.xml", SUITE / "pendulum.xml")  # no factors recorded or given
    ms.scale_file(SUITE / "pendulum.xml", out, length=2, mass=1, time=1)
    np.save(u, np.zeros((10, 3)))
    assert "shape" in one_line_error(capsys, "check-scaled", SUITE / "pendulum.xml", out, "--controls", u)
    assert "keyframe" in one_line_error(capsys, "check-scaled", SUITE / "pendulum.xml", out, "--key", "nope")
    assert "MJCF" in one_line_error(capsys, "check-scaled", tmp_path / "missing.xml", out)


def test_a_diverging_check_names_the_model_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A divergence in check-scaled said 'system 2', not which file diverged."""
    from equiv_bench.cli import main

    stiff = tmp_path / "stiff.xml"
    stiff.write_text(
        '<mujoco><option timestep="0.01"/><worldbody><body name="b"><joint name="j" type="hinge" stiffness="1e9"/>'
        '<geom type="capsule" size="0.02 0.2" mass="1"/></body></worldbody><actuator><motor joint="j"/></actuator></mujoco>'
    )
    scaled = tmp_path / "stiff_s.xml"
    assert main(["scale", str(stiff), "-o", str(scaled), "--length", "2", "--mass", "3", "--time", "1.5"]) == 0
    capsys.readouterr()
    assert main(["check-scaled", str(stiff), str(scaled)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"model 1 ({stiff}): simulation diverged" in err, err
