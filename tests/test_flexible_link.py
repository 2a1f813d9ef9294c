"""The flexible-link model (hinge chain), the analytic hub-beam frequencies and the ``modes`` command."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from equiv_bench.cli import main
from equiv_bench.models import to_xml
from equiv_bench.models.flexible_link import (
    NUMERIC_DIMENSIONS,
    flexible_link_spec,
    hub_beams_from_model,
    plane_frequencies,
    section_area,
)
from equiv_bench.models.hub_beam import frequency_function, hub_beam_frequencies, hub_beam_roots, hub_beams
from equiv_bench.models.link_checks import shape_macs, static_compliance
from equiv_bench.models.modes import natural_frequencies, stiffness_and_mass
from equiv_bench.models.timestep import check_healthy, default_timestep, disable_autoreset
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.system import System, load_system, read_yaml, system_from_dict

ROOT = Path(__file__).resolve().parents[1]
EARTH = ROOT / "experiments/systems/flexible_link_earth.yaml"
MOON = ROOT / "experiments/systems/flexible_link_moon.yaml"
DESIGN = ROOT / "experiments/designs/flexible_link_moon.yaml"
FILES = {"earth": EARTH, "moon": MOON}
PLANES = {"horizontal": ("Ix", "Ih1"), "vertical": ("Iy", "Ih2")}


@pytest.fixture(scope="module")
def systems() -> dict[str, System]:
    return {k: load_system(p) for k, p in FILES.items()}


@pytest.fixture(scope="module")
def scales():
    return load_design(DESIGN).scales


@pytest.fixture(scope="module")
def models(systems) -> dict[str, mujoco.MjModel]:
    return {k: flexible_link_spec(s).compile() for k, s in systems.items()}


def first_flexible(model: mujoco.MjModel, plane: str) -> float:
    w = plane_frequencies(model)[plane]
    return float(w[w > 0][0])


def variant(path: Path, **extra: str) -> System:
    """The system file with extra parameters (values with units)."""
    data = read_yaml(path)
    data["parameters"] = dict(data["parameters"]) | extra
    return system_from_dict(data, source=str(path))


class _MujocoWarnings:
    """Collects MuJoCo's warnings (its user warning callback) and Python warnings."""

    def __enter__(self) -> list[str]:
        self.messages: list[str] = []
        self._old = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(self.messages.append)
        self._py = warnings.catch_warnings(record=True)
        self._caught = self._py.__enter__()
        warnings.simplefilter("always")
        return self.messages

    def __exit__(self, *exc) -> None:
        self._py.__exit__(*exc)
        mujoco.set_mju_user_warning(self._old)
        self.messages.extend(str(w.message) for w in self._caught)


# ------------------------------------------------------------------ hub-beam equation
def test_hub_beam_limits() -> None:
    assert hub_beam_roots(math.inf, 3) == pytest.approx([1.8751040687, 4.6940911330, 7.8547574382], rel=1e-9)  # clamped-free
    assert hub_beam_roots(1e12, 1)[0] == pytest.approx(1.8751040687, rel=1e-9)
    assert hub_beam_roots(0.0, 2) == pytest.approx([3.9266023120, 7.0685827456], rel=1e-9)  # pinned-free, tan b = tanh b
    assert hub_beam_roots(1e-12, 1)[0] == pytest.approx(3.9266023120, rel=1e-9)


def test_hub_beam_earth_root_and_high_roots() -> None:
    eta = 0.5 / 0.27
    beta = hub_beam_roots(eta, 300)
    assert beta[0] == pytest.approx(1.9517, abs=5e-5)
    assert np.all(np.diff(beta) > 0.7) and np.all(np.isfinite(beta))
    # Far beyond cosh overflow (b > 710) the roots approach the clamped-free (k - 1/2) pi.
    assert beta[-1] == pytest.approx(299.5 * math.pi, abs=1e-9)
    assert np.abs(frequency_function(beta, eta)).max() < 1e-9 * eta * beta[-1] ** 3


def test_hub_beam_frequency_earth(systems) -> None:
    for plane, beam in hub_beams(systems["earth"]).items():
        assert beam.eta == pytest.approx(1.852, abs=5e-4), plane
        assert beam.omegas(1)[0] == pytest.approx(55.59, abs=5e-3)  # Eq. 4 as corrected in docs/paper_errata.md
    assert hub_beam_frequencies(69e9, 1e-8 / 12, 0.27, 1.0, 0.5, 1)[0] == pytest.approx(55.59, abs=5e-3)


# ------------------------------------------------------------------ model structure
def test_layout_names_and_conventions(systems, models) -> None:
    s, m = systems["earth"], models["earth"]
    n = s.options["segments"]
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)}
    assert names == {"joint1", "joint2"} | {f"bend{k}_{a}" for k in range(1, n + 1) for a in "zy"}
    bodies = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(m.nbody)]
    assert bodies == ["world", "hub"] + [f"seg{k}" for k in range(1, n + 1)]
    for j in ("motor1", "motor2"):
        a = m.actuator(j)
        assert m.joint(a.trnid[0]).name == "joint" + j[-1] and a.gear[0] == 1.0 and a.ctrllimited[0] == 0
    assert m.joint("joint1").armature[0] == s.value("Ih1") and m.joint("joint2").armature[0] == s.value("Ih2")
    assert np.allclose(m.opt.gravity, [0, 0, -s.value("g")]) and m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, "side") >= 0
    assert (m.geom_contype == 0).all() and (m.geom_conaffinity == 0).all()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.site("tip").xpos == pytest.approx([s.value("l"), 0, 0], abs=1e-12)
    # Positive joint1 swings the tip towards +y, positive joint2 raises it.
    for joint, axis in (("joint1", 1), ("joint2", 2)):
        d.qpos[:] = 0
        d.qpos[m.joint(joint).qposadr[0]] = 0.1
        mujoco.mj_forward(m, d)
        assert d.site("tip").xpos[axis] == pytest.approx(s.value("l") * math.sin(0.1), rel=1e-12)


def test_masses_and_hub_inertia(systems, models) -> None:
    for key, s in systems.items():
        m = models[key]
        rho, length = s.value("rho"), s.value("l")
        assert m.body_mass.sum() == pytest.approx(rho * length, rel=1e-12)
        assert m.body_subtreemass[1] == pytest.approx(rho * length, rel=1e-12)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        rho_v = rho / section_area(s.values())
        # About the hub axis: rotor + thin rod rho l^3 / 3 + the section's rotary inertia rho_v I l.
        for joint, (I_name, Ih) in zip(("joint1", "joint2"), PLANES.values(), strict=True):
            dof = m.joint(joint).dofadr[0]
            expected = s.value(Ih) + rho * length**3 / 3 + rho_v * s.value(I_name) * length
            assert M[dof, dof] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("discretisation", ["uniform", "modal"])
def test_static_tip_compliance(systems, discretisation) -> None:
    """Hub locked, gravity off: tip deflection under a tip force.

    Uniform: the midpoint rule of F l^3 / (3 E I), low by 1 / (4 N^2). Modal: the closed form itself
    (the fit's static equation), to the fit's rounding.
    """
    s = systems["earth"]
    length, E = s.value("l"), s.value("E")
    for n in (4, 10):
        m = flexible_link_spec(s, n, discretisation=discretisation).compile()
        K, _ = stiffness_and_mass(m)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac, None, m.site("tip").id)
        library = static_compliance(m)
        for axis, suffix, I_name, plane in ((1, "_z", "Ix", "horizontal"), (2, "_y", "Iy", "vertical")):
            dofs = [m.joint(f"bend{k}{suffix}").dofadr[0] for k in range(1, n + 1)]
            J = jac[axis, dofs]
            compliance = J @ np.linalg.solve(K[np.ix_(dofs, dofs)], J)
            exact = length**3 / (3 * E * s.value(I_name))
            assert library[plane] == pytest.approx(compliance, rel=1e-12)
            if discretisation == "uniform":  # springs E I / dl at x_k = (k - 1/2) dl
                assert compliance == pytest.approx(exact * (1 - 1 / (4 * n**2)), rel=1e-9)
                assert compliance == pytest.approx(exact, rel=1 / (4 * n**2) + 1e-9)
            else:
                assert compliance == pytest.approx(exact, rel=1e-9)


# ------------------------------------------------------------------ frequencies
def test_shipped_links_match_the_first_three_hub_beam_modes(systems, models) -> None:
    """The shipped links are modal, 5 segments: the first three modes of each plane are the hub-beam's."""
    for key, s in systems.items():
        assert s.options == {"discretisation": "modal", "segments": 5}
        planes = plane_frequencies(models[key])
        for plane, beam in hub_beams(s).items():
            w = planes[plane]
            assert w[w > 0][:3] == pytest.approx(beam.omegas(3), rel=1e-9), (key, plane)


def test_uniform_default_segments_within_half_percent(systems) -> None:
    """``discretisation: uniform`` alone gives the long-standing uniform chain: 10 segments, +0.22%."""
    for key, path in FILES.items():
        data = read_yaml(path) | {"options": {"discretisation": "uniform"}}
        s = system_from_dict(data)
        assert s.options["segments"] == 10
        m = flexible_link_spec(s).compile()
        for plane, beam in hub_beams(s).items():
            err = first_flexible(m, plane) / beam.omegas(1)[0] - 1
            assert 0 < err < 0.005, (key, plane, err)


def test_earth_and_moon_first_frequency(models) -> None:
    assert first_flexible(models["earth"], "horizontal") == pytest.approx(55.59, rel=5e-3)
    assert first_flexible(models["moon"], "horizontal") == pytest.approx(9.50, rel=5e-3)
    for plane in PLANES:
        assert hub_beams_from_model(models["earth"])[plane].omegas(1)[0] == pytest.approx(55.59, abs=5e-3)
        assert hub_beams_from_model(models["moon"])[plane].omegas(1)[0] == pytest.approx(9.50, abs=5e-3)


def test_frequency_ratio_is_time_scale(models, scales) -> None:
    for plane in PLANES:
        ratio = first_flexible(models["earth"], plane) / first_flexible(models["moon"], plane)
        assert ratio == pytest.approx(scales.time, rel=1e-9)
        a = hub_beams_from_model(models["earth"])[plane].omegas(3) / hub_beams_from_model(models["moon"])[plane].omegas(3)
        assert a == pytest.approx(np.full(3, scales.time), rel=1e-9)
    ratios = natural_frequencies(models["earth"])[2:] / natural_frequencies(models["moon"])[2:]
    assert ratios == pytest.approx(np.full(models["earth"].nv - 2, scales.time), rel=1e-9)


def test_second_order_convergence(systems) -> None:
    """Local order between N = 10 and 20.

    The midpoint layout is second order (measured 2.04). A bound of 1.8 leaves room for the
    section's rotary inertia, which the Euler-Bernoulli equation leaves out: it lowers the
    frequency by a constant ~2e-5 (relative), which bends the order upwards at large N only, and
    still fails a first-order layout (the naive clamp spring E I / dl measures 0.94) by far.
    """
    s = systems["earth"]
    exact = hub_beams(s)["horizontal"].omegas(1)[0]

    def order(layout: str) -> float:
        e10, e20 = (
            abs(first_flexible(flexible_link_spec(s, n, discretisation="uniform", layout=layout).compile(), "horizontal") / exact - 1)
            for n in (10, 20)
        )
        return math.log(e10 / e20) / math.log(2)

    assert order("midpoint") >= 1.8
    assert order("clamp") >= 1.8  # full segments, 2 E I / dl at the clamp
    assert order("clamp-naive") < 1.2  # E I / dl at the clamp: first order (docs/mujoco_notes.md)


def test_timestep_is_the_default_of_the_fastest_mode(systems, models) -> None:
    for key, s in systems.items():
        m = models[key]
        omega_max = natural_frequencies(m).max()
        assert m.opt.timestep == pytest.approx(default_timestep(omega_max, s.value("Omega")), rel=1e-12)
        assert m.opt.timestep * omega_max < 2.0


# ------------------------------------------------------------------ running it
def test_compiles_and_runs_without_warnings(systems, scales) -> None:
    """Earth for 1 s, the Moon for the equivalent 1 s x time scale (same step count), fixed torques.

    The torques are the same fraction of each link's gravity torque ``m g l / 2``, so the runs
    are equivalent: the joint angles agree step for step.
    """
    final = {}
    for key, s in systems.items():
        with _MujocoWarnings() as messages:
            m = flexible_link_spec(s).compile()
            disable_autoreset(m)
            d = mujoco.MjData(m)
            d.ctrl[:] = np.array([0.2, 0.9]) * s.value("m") * s.value("g") * s.value("l") / 2
            duration = 1.0 * (scales.time if key == "moon" else 1.0)
            steps = round(duration / m.opt.timestep)
            mujoco.mj_step(m, d, nstep=steps)
        assert messages == [], key
        assert all(d.warning[w].number == 0 for w in range(len(d.warning))), key
        check_healthy(m, d, key)
        assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
        assert d.time == pytest.approx(duration, abs=m.opt.timestep)
        final[key] = (steps, d.qpos.copy())
    assert final["earth"][0] == final["moon"][0]
    assert abs(final["earth"][1][1]) > 0.1  # it moved
    assert final["moon"][1] == pytest.approx(final["earth"][1], abs=1e-10)  # measured 3e-15 rad


def test_xml_round_trip_keeps_the_model(systems, tmp_path) -> None:
    spec = flexible_link_spec(systems["moon"])
    m = spec.compile()
    path = tmp_path / "moon.xml"
    path.write_text(to_xml(spec))
    m2 = mujoco.MjModel.from_xml_path(str(path))
    for field in ("body_mass", "body_inertia", "body_ipos", "jnt_stiffness", "dof_armature", "dof_damping", "numeric_data"):
        assert np.array_equal(getattr(m, field), getattr(m2, field)), field
    assert m2.opt.timestep == m.opt.timestep


# ------------------------------------------------------------------ similitude of the compiled models
def _scaled_pair(scales) -> tuple[mujoco.MjModel, mujoco.MjModel]:
    """Earth and Moon models with damping, torsion and torque limits, the Moon's scaled by the design."""
    M, L, T = scales.mass, scales.length, scales.time
    torque = M * L**2 / T**2
    earth = variant(EARTH, eta="2e6 Pa*s", G="26 GPa", Jt="1.406e-9 m^4", tau_max1="3 N*m", tau_max2="4 N*m")
    moon = variant(
        MOON,
        eta=f"{2e6 * M / (L * T)!r} Pa*s",
        G=f"{26e9 * M / (L * T**2)!r} Pa",
        Jt=f"{1.406e-9 * L**4!r} m^4",
        tau_max1=f"{3 * torque!r} N*m",
        tau_max2=f"{4 * torque!r} N*m",
    )
    return flexible_link_spec(earth).compile(), flexible_link_spec(moon).compile()


def test_compiled_fields_scale_by_the_design_factors(scales) -> None:
    e, m = _scaled_pair(scales)
    M, L, T = scales.mass, scales.length, scales.time
    inertia, torque = M * L**2, M * L**2 / T**2
    expected: dict[str, float | list[float]] = {
        "body_mass": M,
        "body_subtreemass": M,
        "body_pos": L,
        "body_ipos": L,
        "body_inertia": inertia,
        "body_invweight0": [1 / M, 1 / inertia],
        "dof_armature": inertia,
        "dof_M0": inertia,
        "dof_invweight0": 1 / inertia,
        "dof_length": L,
        "jnt_stiffness": torque,
        "dof_damping": torque * T,
        "actuator_ctrlrange": torque,
        "actuator_acc0": 1 / inertia,
        "geom_size": L,
        "geom_pos": L,
        "geom_rbound": L,
        "geom_friction": [1, L, L],
        "geom_solref": [T, 1],
        "jnt_solref": [T, 1],
        "dof_solref": [T, 1],
        "site_pos": L,
        "site_size": L,
        "cam_pos": L,
        "cam_pos0": L,
        "cam_poscom0": L,
        "cam_ipd": L,
        "light_pos": L,
        "light_pos0": L,
        "light_poscom0": L,
    }
    for field, factor in expected.items():
        a, b = getattr(e, field), getattr(m, field)
        assert a.shape == b.shape and np.abs(a).max() > 0, field
        assert b == pytest.approx(a * np.asarray(factor), rel=1e-9, abs=0), field
    finite = e.geom_type != mujoco.mjtGeom.mjGEOM_PLANE  # a plane's bounding box is infinite in z
    assert m.geom_aabb[finite] == pytest.approx(e.geom_aabb[finite] * L, rel=1e-9)
    for field in ("light_range", "light_bulbradius"):  # float32 in mjModel
        assert getattr(m, field) == pytest.approx(getattr(e, field) * L, rel=1e-6), field
    assert m.opt.timestep == pytest.approx(e.opt.timestep * T, rel=1e-9)
    assert m.opt.gravity == pytest.approx(e.opt.gravity * L / T**2, rel=1e-9)
    assert m.stat.extent == pytest.approx(e.stat.extent * L, rel=1e-12)
    assert m.stat.center == pytest.approx(e.stat.center * L, rel=1e-12)
    assert m.stat.meanmass == pytest.approx(e.stat.meanmass * M, rel=1e-12)
    assert m.stat.meaninertia == pytest.approx(e.stat.meaninertia * inertia, rel=1e-12)
    # Each numeric <custom> field scales by its own dimension.
    for i in range(e.nnumeric):
        key = mujoco.mj_id2name(e, mujoco.mjtObj.mjOBJ_NUMERIC, i).removeprefix("equiv_")
        a, b = e.numeric_data[e.numeric_adr[i]], m.numeric_data[m.numeric_adr[i]]
        assert b == pytest.approx(a * scales.factor(NUMERIC_DIMENSIONS[key]), rel=1e-9), key
    # Nothing else with a number in it may differ.
    skip = {"numeric_data", "light_range", "light_bulbradius", "geom_aabb"}
    for field in dir(e):
        a = getattr(e, field, None)
        if field.startswith("_") or field in expected or field in skip or not isinstance(a, np.ndarray) or a.dtype.kind != "f":
            continue
        assert np.array_equal(a, getattr(m, field)), field


# ------------------------------------------------------------------ optional parameters
def test_torsion_only_with_G_and_Jt(systems, models) -> None:
    earth = models["earth"]
    assert not any(mujoco.mj_id2name(earth, mujoco.mjtObj.mjOBJ_JOINT, j).startswith("twist") for j in range(earth.njnt))
    assert "torsion" not in plane_frequencies(models["earth"])
    s = variant(EARTH, G="26 GPa", Jt="1.406e-9 m^4")
    n = 10
    uniform = flexible_link_spec(s, n, discretisation="uniform").compile()
    for k in range(1, n + 1):
        assert uniform.jnt_stiffness[uniform.joint(f"twist{k}").id] == pytest.approx(26e9 * 1.406e-9 * n / s.value("l"), rel=1e-12)
        assert uniform.joint(f"twist{k}").axis == pytest.approx([1, 0, 0])
    # Bending is unchanged; the torsion modes approach the clamped-free shaft (uniform) or are its first three (modal).
    no_torsion = flexible_link_spec(systems["earth"], n, discretisation="uniform").compile()
    assert first_flexible(uniform, "horizontal") == pytest.approx(first_flexible(no_torsion, "horizontal"), rel=1e-12)
    jx = s.value("rho") / section_area(s.values()) * (s.value("Ix") + s.value("Iy"))
    shaft = (2 * np.arange(1, 4) - 1) * math.pi / 2 * math.sqrt(26e9 * 1.406e-9 / (jx * s.value("l") ** 2))
    assert plane_frequencies(uniform)["torsion"][0] == pytest.approx(shaft[0], rel=5e-3)
    modal = flexible_link_spec(s).compile()  # the first torsion mode, its shape and the static twist
    assert plane_frequencies(modal)["torsion"][0] == pytest.approx(shaft[0], rel=1e-9)
    assert shape_macs(modal)["torsion"][0] >= 0.99
    assert static_compliance(modal)["torsion"] == pytest.approx(s.value("l") / (26e9 * 1.406e-9), rel=1e-9)
    assert first_flexible(modal, "horizontal") == pytest.approx(first_flexible(models["earth"], "horizontal"), rel=1e-12)


@pytest.mark.parametrize("discretisation", ["uniform", "modal"])
def test_eta_gives_kelvin_voigt_damping(systems, models, discretisation) -> None:
    assert (models["earth"].dof_damping == 0).all()
    s = variant(EARTH, eta="2e6 Pa*s", G="26 GPa", Jt="1.406e-9 m^4")
    m = flexible_link_spec(s, discretisation=discretisation).compile()
    n, dl = s.options["segments"], s.value("l") / s.options["segments"]
    if discretisation == "uniform":
        for k in range(1, n + 1):
            assert m.dof_damping[m.joint(f"bend{k}_z").dofadr[0]] == pytest.approx(2e6 * s.value("Ix") / dl, rel=1e-12)
            assert m.dof_damping[m.joint(f"bend{k}_y").dofadr[0]] == pytest.approx(2e6 * s.value("Iy") / dl, rel=1e-12)
    for joint in ("joint1", "joint2"):
        assert m.dof_damping[m.joint(joint).dofadr[0]] == 0
    # Kelvin-Voigt: damping proportional to stiffness, ratio eta / E, on every bending and torsion hinge.
    sprung = m.jnt_stiffness > 0
    assert sprung.sum() == 3 * n
    assert m.dof_damping[m.jnt_dofadr[sprung]] / m.jnt_stiffness[sprung] == pytest.approx(np.full(3 * n, 2e6 / s.value("E")), rel=1e-12)


def test_torque_limits() -> None:
    m = flexible_link_spec(variant(EARTH, tau_max1="3 N*m", tau_max2="4 N*m")).compile()
    assert m.actuator_ctrllimited.tolist() == [1, 1]
    assert m.actuator_ctrlrange.tolist() == [[-3, 3], [-4, 4]]


def test_segments_option_and_argument(systems) -> None:
    s = systems["earth"]
    assert flexible_link_spec(s, 4).compile().nv == 2 + 2 * 4
    data = read_yaml(EARTH) | {"options": {"segments": 6}}
    assert flexible_link_spec(system_from_dict(data)).compile().nv == 2 + 2 * 6


# ------------------------------------------------------------------ the modes command
def test_modes_command_table(capsys) -> None:
    assert main(["modes", str(EARTH)]) == 0
    out = capsys.readouterr().out
    assert "horizontal" in out and "vertical" in out and "55.59" in out and "rel. error" in out
    assert "2 rigid-body mode(s)" in out


def test_modes_command_json(capsys, tmp_path, systems) -> None:
    assert main(["modes", str(MOON), "--json", "--count", "4", "--segments", "8"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["segments"] == 8 and len(data["modes"]) == 4 and data["rigid_modes"] == 2
    first = data["modes"][0]
    assert first["order"] == 1 and first["analytic"] == pytest.approx(9.50, abs=5e-3)
    assert data["discretisation"] == "modal"
    assert all(abs(r["relative_error"]) < 1e-9 and r["mac"] >= 0.99 for r in data["modes"])
    assert {p: abs(st["relative_error"]) < 1e-9 for p, st in data["static"].items()} == {"horizontal": True, "vertical": True}
    assert first["omega_over_Omega"] == pytest.approx(first["omega"] / systems["moon"].value("Omega"))
    # The same from the model file alone (its <custom> fields).
    path = tmp_path / "moon.xml"
    path.write_text(to_xml(flexible_link_spec(systems["moon"], 8)))
    assert main(["modes", str(path), "--json", "--count", "4"]) == 0
    assert json.loads(capsys.readouterr().out)["modes"] == data["modes"]


@pytest.mark.parametrize("arg", ["no/such/link.yaml", "no/such/model.xml", "pyproject.toml"])
def test_modes_command_bad_file(arg, capsys) -> None:
    assert main(["modes", str(ROOT / arg)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("equiv-bench: error:")
