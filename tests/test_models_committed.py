"""The four committed models: fresh, loadable, warning-free, and scaled exactly as designed."""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS, MODELS

from equiv_bench.models import build_xml
from equiv_bench.models.flexible_link import NUMERIC_DIMENSIONS as FLEXIBLE_NUMERIC
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.system import load_system
from equiv_bench.similitude.units import Dimension

#: committed model -> the system file it is built from
COMMITTED = {
    "rigid_arm_moon": "rigid_arm_moon",
    "rigid_arm_earth": "rigid_arm_earth",
    "flexible_link_earth": "flexible_link_earth",
    "flexible_link_moon": "flexible_link_moon",
}
#: (system-1 model, system-2 model, design file): pairs that must differ by the scale factors
PAIRS = [
    ("rigid_arm_moon", "rigid_arm_earth", "rigid_arm_earth"),
    ("flexible_link_earth", "flexible_link_moon", "flexible_link_moon"),
]
L, M, T = Dimension.of(L=1), Dimension.of(M=1), Dimension.of(T=1)
#: compiled fields and the dimension of each entry
SCALED_FIELDS: dict[str, Dimension] = {
    "body_mass": M,
    "body_inertia": M * L**2,
    "body_pos": L,
    "body_ipos": L,
    "geom_pos": L,
    "geom_size": L,
    "site_pos": L,
    "site_size": L,
    "cam_pos": L,
    "light_pos": L,
    "dof_armature": M * L**2,
    "dof_damping": M * L**2 / T,
    "jnt_stiffness": M * L**2 / T**2,
    "actuator_ctrlrange": M * L**2 / T**2,
}
#: dimension of each <custom> numeric field (``equiv_<name>``) of the generated models
NUMERIC = {"Omega": T**-1} | FLEXIBLE_NUMERIC
UNSCALED_FIELDS = ("body_quat", "body_iquat", "geom_quat", "jnt_axis", "jnt_type", "body_parentid", "actuator_gear")


def _model_path(name: str) -> Path:
    return MODELS / f"{name}.xml"


#: Relative difference of a number in a committed model from the regenerated one that counts as
#: the same value: derived numbers (a timestep from the model's eigenvalues) move in their last
#: digits between MuJoCo and scipy releases (3.902874773846765e-05 vs 3.9028747738467647e-05).
SAME_NUMBER_RTOL = 1e-12


def _numbers(text: str) -> list[float] | None:
    try:
        return [float(x) for x in text.split()]
    except ValueError:
        return None


def xml_differences(committed: str, regenerated: str, path: str = "mujoco") -> list[str]:
    """Where two MJCF texts differ: element names, attributes and text exactly, numbers to :data:`SAME_NUMBER_RTOL`."""
    a, b = ElementTree.fromstring(committed), ElementTree.fromstring(regenerated)
    out: list[str] = []

    def walk(x: ElementTree.Element, y: ElementTree.Element, where: str) -> None:
        if x.tag != y.tag or set(x.attrib) != set(y.attrib):
            out.append(f"{where}: <{x.tag} {sorted(x.attrib)}> vs <{y.tag} {sorted(y.attrib)}>")
            return
        for key, u in x.attrib.items():
            v = y.attrib[key]
            nu, nv = _numbers(u), _numbers(v)
            same = u == v if nu is None or nv is None or len(nu) != len(nv) else np.allclose(nu, nv, rtol=SAME_NUMBER_RTOL, atol=0)
            if not same:
                out.append(f"{where}/@{key}: {u!r} vs {v!r}")
        if len(x) != len(y):
            out.append(f"{where}: {len(x)} children vs {len(y)}")
            return
        for i, (cx, cy) in enumerate(zip(x, y, strict=True)):
            walk(cx, cy, f"{where}/{cx.tag}[{i}]")

    walk(a, b, path)
    return out


@pytest.mark.parametrize("name", COMMITTED)
def test_committed_model_is_fresh(name: str) -> None:
    """Regenerating from the system file gives the committed XML: the same elements and attributes,
    every number to 1e-12 (not byte for byte: the last digit of a derived number is the libraries')."""
    system = load_system(EXPERIMENTS / "systems" / f"{COMMITTED[name]}.yaml")
    differences = xml_differences(_model_path(name).read_text(), build_xml(system))
    assert not differences, f"models/{name}.xml is stale (run equiv-bench build): " + "; ".join(differences[:5])


def test_the_freshness_check_sees_a_changed_number_and_ignores_the_last_digit() -> None:
    """The comparison's negative control: a value off by 1e-9 is stale, one off in its 16th digit is not."""
    text = _model_path("flexible_link_earth").read_text()
    step = ElementTree.fromstring(text).find("option").attrib["timestep"]

    def nudged(rel: float) -> str:
        return text.replace(f'timestep="{step}"', f'timestep="{float(step) * (1 + rel)!r}"')

    assert xml_differences(text, nudged(1e-9)) and not xml_differences(text, nudged(4e-16))
    assert xml_differences(text, text.replace("<geom ", '<geom group="3" ', 1))


@pytest.mark.parametrize("name", COMMITTED)
def test_committed_model_runs_one_second_without_warnings(name: str) -> None:
    """Plain MjModel.from_xml_path loads it; 1 s of its own time under fixed torques: no warning, finite."""
    m = mujoco.MjModel.from_xml_path(str(_model_path(name)))
    d = mujoco.MjData(m)
    torque_scale = float(m.body_mass.sum() * m.stat.extent * 9.81)
    d.ctrl[:] = 0.01 * torque_scale
    mujoco.mj_step(m, d, nstep=round(1.0 / m.opt.timestep))
    assert all(w.number == 0 for w in d.warning), [mujoco.mjtWarning(i).name for i, w in enumerate(d.warning) if w.number]
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert d.time == pytest.approx(1.0, abs=2 * m.opt.timestep)


@pytest.mark.parametrize(("name1", "name2", "design_file"), PAIRS)
def test_pair_differs_exactly_by_scale_factors(name1: str, name2: str, design_file: str) -> None:
    """Every dimensional compiled field of model 2 is model 1's times the design's factor (1e-9)."""
    m1 = mujoco.MjModel.from_xml_path(str(_model_path(name1)))
    m2 = mujoco.MjModel.from_xml_path(str(_model_path(name2)))
    scales = load_design(EXPERIMENTS / "designs" / f"{design_file}.yaml").scales
    for field, dim in SCALED_FIELDS.items():
        a, b = getattr(m1, field), getattr(m2, field)
        assert a.shape == b.shape, field
        np.testing.assert_allclose(b, a * scales.factor(dim), rtol=1e-9, atol=0, err_msg=field)
    assert m1.nnumeric == m2.nnumeric
    for i in range(m1.nnumeric):
        name = m1.numeric(i).name
        dim = NUMERIC[name.removeprefix("equiv_")]
        np.testing.assert_allclose(m2.numeric(i).data, m1.numeric(i).data * scales.factor(dim), rtol=1e-9, err_msg=name)
    for field in UNSCALED_FIELDS:
        np.testing.assert_allclose(getattr(m2, field), getattr(m1, field), rtol=0, atol=1e-12, err_msg=field)
    np.testing.assert_allclose(m2.opt.gravity, m1.opt.gravity * scales.factor(L / T**2), rtol=1e-9)
    assert m2.opt.timestep == pytest.approx(m1.opt.timestep * scales.time, rel=1e-9)


@pytest.mark.parametrize("damped", [False, True], ids=["undamped", "damped"])
@pytest.mark.parametrize("name", COMMITTED)
def test_euler_steps_exactly_as_implicitfast(name: str, damped: bool) -> None:
    """The generated models' Euler (joint damping implicit) equals implicitfast bit for bit.

    implicitfast differs from Euler only by the velocity derivatives of actuator and fluid
    forces; plain torque motors have none. Euler is the cheaper of the two (models/timestep.py).
    """
    finals = []
    for integrator in (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST):
        model = mujoco.MjModel.from_xml_path(str(_model_path(name)))
        if damped:
            model.dof_damping[:] = 0.5
        model.opt.integrator = integrator
        d = mujoco.MjData(model)
        d.qpos[:2] = (0.4, -0.3)
        rng = np.random.default_rng(0)
        torque_scale = float(model.body_mass.sum() * model.stat.extent * 9.81)
        for _ in range(20):
            d.ctrl[:] = rng.uniform(-0.05, 0.05, model.nu) * torque_scale
            mujoco.mj_step(model, d, 50)
        finals.append(np.concatenate([d.qpos, d.qvel, d.qacc]))
    assert mujoco.mjtIntegrator(mujoco.MjModel.from_xml_path(str(_model_path(name))).opt.integrator).name == "mjINT_EULER"
    assert np.array_equal(finals[0], finals[1])
    assert abs(finals[0][0] - 0.4) > 1e-5  # joint 1 moved (on the flexible link it feels no gravity: the torque moved it)


def test_euler_and_implicitfast_differ_once_an_actuator_has_a_velocity_gain() -> None:
    """Negative control of the test above: with a kv on the motors implicitfast integrates it implicitly, Euler not."""
    finals = []
    for integrator in (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_IMPLICITFAST):
        model = mujoco.MjModel.from_xml_path(str(_model_path("rigid_arm_earth")))
        model.actuator_biastype[:] = mujoco.mjtBias.mjBIAS_AFFINE
        model.actuator_biasprm[:, 2] = -50.0  # force = ctrl - 50 qd
        model.opt.integrator = integrator
        d = mujoco.MjData(model)
        d.qpos[:2] = (0.4, -0.3)
        mujoco.mj_step(model, d, 1000)
        finals.append(d.qpos.copy())
    assert np.abs(finals[0] - finals[1]).max() > 1e-9
