"""The flexible link's modal discretisation (docs/flexible_link.md): the fit, what it must show
against the hub-beam (frequencies, MAC, static and step responses), its exact scaling between
equivalent links, and the ``discretisation`` option; each with the uniform chain as the
negative control that the same check fails."""

from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS

from equiv_bench.errors import InputError
from equiv_bench.models.flexible_link import flexible_link_spec, plane_frequencies, plane_modes
from equiv_bench.models.hub_beam import HubBeam, boundary_matrix, hub_beam_roots, hub_beams, mode_shape_coefficients
from equiv_bench.models.link_checks import analytic_compliance, shape_macs, static_compliance, step_response
from equiv_bench.models.modal_fit import (
    MODAL_HINGE_FRACTION,
    UNIFORM_HINGE_FRACTION,
    bending_fit,
    bending_matrices,
    fit_tolerance,
    fitted_modes,
    hinge_positions,
    torsion_fit,
    torsion_matrices,
)
from equiv_bench.models.modes import stiffness_and_mass
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.system import System, load_system, read_yaml, system_from_dict

EARTH = EXPERIMENTS / "systems" / "flexible_link_earth.yaml"
MOON = EXPERIMENTS / "systems" / "flexible_link_moon.yaml"
#: (horizontal, vertical) hub ratios Ih / (rho l^3): each of 0.1, 1 and 10 in each plane.
HUB_RATIOS = [(0.1, 10.0), (10.0, 0.1), (1.0, 1.0)]
PLANES = ("horizontal", "vertical")


def link(eta1: float, eta2: float, options: dict | None = None, **parameters: str) -> System:
    """The Earth link with hub ratios ``eta1``, ``eta2`` and a vertical area moment twice the horizontal (the planes differ)."""
    data = read_yaml(EARTH)
    rho_l3 = 2700 * 0.01**2 * 1.0**3
    data["parameters"] = dict(data["parameters"]) | {
        "Iy": "(1 cm)**4 / 6",
        "Ih1": f"{eta1 * rho_l3!r} kg*m^2",
        "Ih2": f"{eta2 * rho_l3!r} kg*m^2",
    } | parameters
    data["options"] = options or {}
    return system_from_dict(data, source="<test link>")


def flexible(model: mujoco.MjModel, plane: str, count: int = 3) -> np.ndarray:
    w = plane_frequencies(model)[plane]
    return w[w > 0][:count]


# ------------------------------------------------------------------ must show
@pytest.mark.parametrize("segments", [5, 6])
@pytest.mark.parametrize("ratios", HUB_RATIOS, ids=lambda r: f"eta{r[0]:g}-{r[1]:g}")
def test_modes_shapes_and_static_deflection(ratios, segments) -> None:
    """First three modes of each plane: the hub-beam's (floor 0.1%; exact by the fit, 1e-9 asserted);
    their shapes' MAC at the segment nodes >= 0.99 (measured 0.9952 at the worst, 5 segments, hub
    ratio 0.1); the static tip deflection the cantilever's (floor 0.5%; 1e-9 asserted)."""
    s = link(*ratios, {"segments": segments})
    assert s.options["discretisation"] == "modal"
    m = flexible_link_spec(s).compile()
    beams = hub_beams(s)
    macs, static, closed = shape_macs(m), static_compliance(m), analytic_compliance(m)
    for plane in PLANES:
        assert flexible(m, plane) == pytest.approx(beams[plane].omegas(3), rel=1e-9), plane
        assert (macs[plane] >= 0.99).all(), (plane, macs[plane])
        assert static[plane] == pytest.approx(closed[plane], rel=1e-9), plane


@pytest.mark.parametrize("ratios", HUB_RATIOS, ids=lambda r: f"eta{r[0]:g}-{r[1]:g}")
def test_the_uniform_chain_misses_the_same_targets(ratios) -> None:
    """Negative control: the same checks on the uniform chain of 5 segments fail (frequencies 0.9-5%
    high, static deflection 1% low); at 4 segments its third shape's MAC is below 0.99."""
    s = link(*ratios, {"discretisation": "uniform", "segments": 5})
    m = flexible_link_spec(s).compile()
    beams, static, closed = hub_beams(s), static_compliance(m), analytic_compliance(m)
    for plane in PLANES:
        assert (flexible(m, plane) / beams[plane].omegas(3) - 1 > 1e-3).all(), plane
        assert static[plane] / closed[plane] - 1 == pytest.approx(-1 / (4 * 5**2), rel=1e-9)
    coarse = flexible_link_spec(s, 4).compile()
    assert all(shape_macs(coarse)[plane][2] < 0.99 for plane in PLANES)


@pytest.mark.parametrize("ratios", HUB_RATIOS, ids=lambda r: f"eta{r[0]:g}-{r[1]:g}")
def test_step_response_within_one_percent_of_the_modal_superposition(ratios) -> None:
    """A step of hub torque, gravity off, ten periods of the first mode: the tip deflection of the
    default modal link (5 segments, its own default step) stays within 1% of its peak from the
    hub-beam's modal superposition, in both planes (measured 0.29-0.57%, mostly the integrator's
    half-step lag, 0.03-0.08% at a sixteenth of the step: docs/flexible_link.md). Negative control:
    the uniform chain of 10 segments (the previous default) is 4.7-7.6% off over the same run."""
    s = link(*ratios)
    modal = flexible_link_spec(s).compile()
    uniform = flexible_link_spec(s, 10, discretisation="uniform").compile()
    for plane in PLANES:
        r = step_response(modal, plane)
        assert np.abs(r.reference).max() == pytest.approx(1e-4 * s.value("l"), rel=1e-9)
        assert r.error < 1e-2, (plane, r.error)
        assert step_response(uniform, plane).error > 1e-2, plane


# ------------------------------------------------------------------ exact scaling
def test_fit_is_a_function_of_the_pi_groups_only() -> None:
    """Two links of other sizes and materials with the same hub ratio and rotary-inertia ratio get the
    same stiffness factors bit for bit, so their stiffnesses scale exactly; a hub ratio 0.1% off gets
    other factors (negative control)."""
    a = link(1.0, 1.0)
    b_data = read_yaml(EARTH)
    # Three times as long, a quarter as dense, E x 7: every pi group of the fit kept.
    b_data["parameters"] = dict(b_data["parameters"]) | {
        "l": "3 m",
        "d": "0.03 m",
        "rho_v": "675 kg/m^3",
        "E": "483 GPa",
        "Ix": "(3 cm)**4 / 12",
        "Iy": "(3 cm)**4 / 6",
        "Ih1": f"{675 * 0.03**2 * 27!r} kg*m^2",
        "Ih2": f"{675 * 0.03**2 * 27!r} kg*m^2",
    }
    b = system_from_dict(b_data)
    ma, mb = flexible_link_spec(a).compile(), flexible_link_spec(b).compile()
    for plane, key in (("horizontal", "Ix"), ("vertical", "Iy")):
        ra = a.value(key) / (a.value("d") ** 2 * a.value("l") ** 2)
        rb = b.value(key) / (b.value("d") ** 2 * b.value("l") ** 2)
        ea, eb = (s.value("Ih1") / (s.value("rho") * s.value("l") ** 3) for s in (a, b))
        assert bending_fit(ea, ra, 5) == bending_fit(eb, rb, 5)
        other = np.array(bending_fit(ea * 1.01, ra, 5).factors) / np.array(bending_fit(ea, ra, 5).factors) - 1
        assert np.abs(other).max() > 1e-8
        suffix = "_z" if plane == "horizontal" else "_y"
        ka = np.array([ma.joint(f"bend{k}{suffix}").stiffness[0] for k in range(1, 6)])
        kb = np.array([mb.joint(f"bend{k}{suffix}").stiffness[0] for k in range(1, 6)])
        scale = (b.value("E") * b.value(key) / b.value("l")) / (a.value("E") * a.value(key) / a.value("l"))
        assert np.abs(kb / (ka * scale) - 1).max() < 1e-13, plane


def test_earth_and_moon_stiffnesses_scale_exactly_in_both_layouts() -> None:
    """The shipped Moon link's joint stiffnesses are the Earth link's times the design's torque scale,
    to rounding, in the modal layout and the uniform one."""
    scales = load_design(EXPERIMENTS / "designs" / "flexible_link_moon.yaml").scales
    torque = scales.mass * scales.length**2 / scales.time**2
    earth, moon = load_system(EARTH), load_system(MOON)
    for discretisation in ("modal", "uniform"):
        e, m = (flexible_link_spec(s, discretisation=discretisation).compile() for s in (earth, moon))
        sprung = e.jnt_stiffness > 0
        assert np.abs(m.jnt_stiffness[sprung] / (e.jnt_stiffness[sprung] * torque) - 1).max() < 1e-13, discretisation
        assert m.opt.timestep == pytest.approx(e.opt.timestep * scales.time, rel=1e-12)


@pytest.mark.parametrize(("fraction", "discretisation"), [(MODAL_HINGE_FRACTION, "modal"), (UNIFORM_HINGE_FRACTION, "uniform")])
def test_nondimensional_chain_is_the_compiled_model(fraction, discretisation) -> None:
    """The fit's chain (K, M in units of E I / l and rho l^3, the section's rotary inertia I / (A l^2)
    included) is the compiled MuJoCo model's, plane by plane, to rounding."""
    s = link(0.1, 10.0, {"discretisation": discretisation, "segments": 6})
    m = flexible_link_spec(s).compile()
    K, M = stiffness_and_mass(m)
    length, rho, E, area = s.value("l"), s.value("rho"), s.value("E"), s.value("d") ** 2
    for plane, (Ih, moment) in (("horizontal", ("Ih1", "Ix")), ("vertical", ("Ih2", "Iy"))):
        suffix = "_z" if plane == "horizontal" else "_y"
        dofs = [m.joint("joint1" if plane == "horizontal" else "joint2").dofadr[0]]
        dofs += [m.joint(f"bend{k}{suffix}").dofadr[0] for k in range(1, 7)]
        EI = E * s.value(moment)
        factors = [m.joint(f"bend{k}{suffix}").stiffness[0] / (EI / (length / 6)) for k in range(1, 7)]
        Kc, Mc = bending_matrices(s.value(Ih) / (rho * length**3), 6, fraction, np.array(factors), s.value(moment) / (area * length**2))
        np.testing.assert_allclose(M[np.ix_(dofs, dofs)] / (rho * length**3), Mc, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(K[np.ix_(dofs, dofs)] / (EI / length), Kc, rtol=1e-10, atol=1e-9)


# ------------------------------------------------------------------ the fit over every link a file allows
@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 10, 40])
def test_fit_matches_its_modes_at_every_hub_ratio(n) -> None:
    """From a free hub (eta = 0) to a clamped one (1e4), bending and torsion: the fitted modes and the
    static compliance hold to the fit's tolerance; min(3, n - 1) modes (at 4 segments two, where the
    three have no solution near uniform)."""
    for eta in (0.0, 1e-3, 0.01, 0.1, 1.0, 10.0, 100.0, 1e4):
        fit = bending_fit(eta, 1e-5, n)
        assert fit.modes == fitted_modes(n) or (n == 4 and fit.modes == 2), eta
        K, M = bending_matrices(eta, n, MODAL_HINGE_FRACTION, np.array(fit.factors), 1e-5)
        lam = np.linalg.eigvals(np.linalg.solve(M, K)).real
        omegas = np.sqrt(np.sort(np.clip(lam, 0, None)))[1 : 1 + fit.modes]
        assert omegas == pytest.approx(hub_beam_roots(eta, fit.modes) ** 2, rel=100 * fit_tolerance(n)), eta
        s = hinge_positions(n, MODAL_HINGE_FRACTION)
        assert 3 * np.sum((1 - s) ** 2 / (n * np.array(fit.factors))) == pytest.approx(1.0, rel=100 * fit_tolerance(n))
        assert 0.3 < min(fit.factors) and max(fit.factors) < 8, eta
    twist = torsion_fit(n)
    K, M = torsion_matrices(n, MODAL_HINGE_FRACTION, np.array(twist.factors))
    omegas = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real))[: twist.modes]
    assert omegas == pytest.approx((2 * np.arange(1, twist.modes + 1) - 1) * math.pi / 2, rel=100 * fit_tolerance(n))
    assert np.sum(1 / (n * np.array(twist.factors))) == pytest.approx(1.0, rel=100 * fit_tolerance(n))
    assert twist.modes == min(1, fitted_modes(n))


# ------------------------------------------------------------------ the analytic side
@pytest.mark.parametrize("eta", [0.0, 0.1, 1.852, 10.0, math.inf])
def test_mode_shapes_solve_the_boundary_conditions(eta) -> None:
    """The boundary matrix is singular exactly on the roots of Eq. 5 and not between them."""
    betas = hub_beam_roots(eta, 6)
    for b in betas:
        assert np.linalg.svd(boundary_matrix(float(b), eta))[1][-1] < 1e-12
    for b in 0.5 * (betas[:-1] + betas[1:]):
        assert np.linalg.svd(boundary_matrix(float(b), eta))[1][-1] > 1e-3


def test_mode_shapes_are_orthogonal_and_the_step_response_converges() -> None:
    """Hub-beam modes are orthogonal in rho int phi_i phi_j dx + I_h theta_i theta_j; the modal
    superposition's mean is the quasi-static deflection of a beam clamped to the accelerating hub,
    -11 rho alpha l^5 / (120 E I) (a closed form the superposition does not use); 40 modes agree
    with 60 to 1e-9 of the peak."""
    beam = HubBeam(E=69e9, I_area=1e-8 / 12, rho=0.27, length=1.0, Ih=0.05)
    x, w = np.polynomial.legendre.leggauss(200)
    x, w = 0.5 * (x + 1), 0.5 * w
    shapes = beam.mode_shapes(x, 5)
    slopes = beam.mode_slopes(5)
    h = 1e-5
    central = (beam.mode_shapes(np.array([h]), 5)[:, 0] - beam.mode_shapes(np.array([-h]), 5)[:, 0]) / (2 * h)
    assert slopes == pytest.approx(central, rel=1e-5)  # O(h^2 beta^2) of the difference
    gram = beam.rho * (shapes * w) @ shapes.T + beam.Ih * np.outer(slopes, slopes)
    off = gram - np.diag(np.diag(gram))
    assert np.abs(off).max() < 1e-12 * np.diag(gram).min()
    _, amplitudes = beam.tip_step_terms(2.0, 40)
    alpha = 2.0 / (beam.Ih + beam.rho * beam.length**3 / 3)
    assert amplitudes.sum() == pytest.approx(-11 * beam.rho * alpha * beam.length**5 / (120 * beam.E * beam.I_area), rel=1e-9)
    t = np.linspace(0, 1, 2001)
    ref = beam.tip_step_response(t, 2.0, 60)
    assert np.abs(beam.tip_step_response(t, 2.0, 40) - ref).max() < 1e-9 * np.abs(ref).max()
    betas, coefs = mode_shape_coefficients(beam.eta, 3)
    assert (beam.mode_shapes(np.array([1.0]), 3)[:, 0] > 0).all() and betas == pytest.approx(hub_beam_roots(beam.eta, 3))
    assert coefs.shape == (3, 4)


def test_chain_shapes_of_a_plane_are_its_eigenvectors() -> None:
    """plane_modes gives M-normalised vectors of each plane's (K, M), the frequencies of plane_frequencies."""
    m = flexible_link_spec(link(0.1, 10.0)).compile()
    K, M = stiffness_and_mass(m)
    for plane, (omegas, vectors) in plane_modes(m).items():
        dofs = [m.jnt_dofadr[j] for j in range(m.njnt) if (m.joint(j).name.endswith("_z") or m.joint(j).name == "joint1") == (plane == "horizontal")]
        Kp, Mp = K[np.ix_(dofs, dofs)], M[np.ix_(dofs, dofs)]
        np.testing.assert_allclose(vectors.T @ Mp @ vectors, np.eye(len(dofs)), atol=1e-9)
        np.testing.assert_allclose(Kp @ vectors, Mp @ vectors * omegas**2, atol=1e-6 * np.abs(Kp).max())


# ------------------------------------------------------------------ the option
@pytest.mark.parametrize(
    ("options", "segments"),
    [({}, 5), ({"discretisation": "modal"}, 5), ({"discretisation": "uniform"}, 10), ({"discretisation": "uniform", "segments": 7}, 7)],
)
def test_default_segments_follow_the_discretisation(options, segments) -> None:
    s = link(1.0, 1.0, options)
    assert s.options["segments"] == segments
    assert s.options["discretisation"] == options.get("discretisation", "modal")
    assert flexible_link_spec(s).compile().nv == 2 + 2 * segments


@pytest.mark.parametrize("value", ["modall", "Modal", 3, None, ["modal"], True])
def test_bad_discretisation_is_a_one_line_error(value) -> None:
    data = read_yaml(EARTH) | {"options": {"discretisation": value}}
    with pytest.raises(InputError, match=r"link\.yaml: options\.discretisation: got .*; expected one of modal, uniform"):
        system_from_dict(data, source="link.yaml")


def test_bad_discretisation_from_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from equiv_bench.cli import main

    bad = tmp_path / "link.yaml"
    bad.write_text(EARTH.read_text().replace("discretisation: modal", "discretisation: modle"))
    for args, shown in (
        (["modes", str(bad)], "'modle'"),
        (["build", str(bad)], "'modle'"),
        (["modes", str(EARTH), "--discretisation", "spline"], "'spline'"),
        (["build", str(EXPERIMENTS / "systems" / "rigid_arm_moon.yaml"), "--discretisation", "modal"], "flexible_link"),
    ):
        with pytest.raises(SystemExit) if "spline" in args else contextlib.nullcontext():
            assert main(args) == 2
        out, err = capsys.readouterr()
        assert err.count("\n") == 1 and "discretisation" in err and shown in err and out == "", (args, err)


def test_modes_command_shows_mac_and_static_deflection(capsys) -> None:
    from equiv_bench.cli import main

    assert main(["modes", str(EARTH)]) == 0
    out = capsys.readouterr().out
    assert "(flexible_link, 5 segments, modal)" in out and "MAC" in out and "static tip deflection" in out
    assert main(["modes", str(EARTH), "--discretisation", "uniform", "--segments", "10", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["discretisation"] == "uniform" and data["segments"] == 10
    for plane in PLANES:  # the uniform chain's static deflection: the midpoint rule, low by 1 / (4 N^2)
        assert data["static"][plane]["relative_error"] == pytest.approx(-1 / 400, rel=1e-9)
    assert [r["mac"] for r in data["modes"]][:2] == pytest.approx([1.0, 1.0], abs=1e-4)


# ------------------------------------------------------------------ the paper's flexible experiment, both layouts
def _flexible_pd(folder: Path, discretisation: str, segments: int, moon_errors: dict[str, float] | None = None) -> Path:
    """``flexible_link_pd.yaml``, 1 Earth second, with both links ``discretisation``/``segments`` (system files in ``folder``)."""
    import yaml

    earth = yaml.safe_load(EARTH.read_text()) | {"options": {"discretisation": discretisation, "segments": segments}}
    (folder / "earth.yaml").write_text(yaml.safe_dump(earth, sort_keys=False))
    design = yaml.safe_load((EXPERIMENTS / "designs" / "flexible_link_moon.yaml").read_text()) | {"system": "earth.yaml"}
    design.pop("output")
    (folder / "moon.yaml").write_text(yaml.safe_dump(design, sort_keys=False))
    exp = yaml.safe_load((EXPERIMENTS / "flexible_link_pd.yaml").read_text())
    exp |= {"system1": "earth.yaml", "system2": {"design": "moon.yaml"} | ({"errors": moon_errors} if moon_errors else {}), "duration": {"system1": "1 s"}}
    path = folder / f"flexible_link_pd_{discretisation}.yaml"
    path.write_text(yaml.safe_dump(exp, sort_keys=False))
    return path


@pytest.mark.parametrize(("discretisation", "segments"), [("modal", 5), ("uniform", 10)])
def test_flexible_experiment_is_equivalent_to_rounding_in_both_layouts(tmp_path: Path, discretisation: str, segments: int) -> None:
    """Sec. VI.B (1 Earth second): the Earth and Moon links agree to rounding in every channel, in
    either layout (measured, relative: 6e-14 modal, 2e-13 uniform at the worst, the tip deflection);
    negative control: a Moon hub inertia one part in a million heavy moves the joint angles by
    2.7e-7 of their scale."""
    from equiv_bench.experiment.files import load_experiment
    from equiv_bench.experiment.runner import run

    result = run(load_experiment(_flexible_pd(tmp_path, discretisation, segments)))
    assert result.prepared.sides["system1"].nominal.options["discretisation"] == discretisation
    assert result.prepared.sides["system2"].nominal.options == {"discretisation": discretisation, "segments": segments}
    relative = {c: e.relative for c, e in result.comparison.errors.items()}
    assert set(relative) >= {"q", "qd", "torque", "deflection"} and max(relative.values()) < 1e-11, relative
    broken = run(load_experiment(_flexible_pd(tmp_path, discretisation, segments, {"Ih1": 1e-6})))
    assert broken.comparison.errors["q"].relative > 1e-9
