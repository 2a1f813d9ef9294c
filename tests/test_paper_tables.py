"""The paper's numbers (Tables 1-6, Sec. VI.C), recomputed by the similitude core.

Tolerances follow docs/paper_errata.md: the paper rounded its inputs (J_1 = 0.0444 or
0.0447 instead of Table 1's 0.044), so Tables 2-3 agree to about 1%, Tables 5-6 to 0.5%.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from equiv_bench.cli import main
from equiv_bench.similitude.design import design_equivalent, load_design
from equiv_bench.similitude.pi_groups import pi_groups, system_base
from equiv_bench.similitude.scaling import audit_controllers, differing_groups
from equiv_bench.similitude.system import load_system, system_from_dict
from equiv_bench.similitude.units import FREQUENCY, parse_quantity

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "experiments" / "systems"
DESIGNS = ROOT / "experiments" / "designs"


@pytest.fixture(scope="module")
def moon_arm():
    return load_system(SYSTEMS / "rigid_arm_moon.yaml")


@pytest.fixture(scope="module")
def earth_design():
    return load_design(DESIGNS / "rigid_arm_earth.yaml")


@pytest.fixture(scope="module")
def earth_link():
    return load_system(SYSTEMS / "flexible_link_earth.yaml")


@pytest.fixture(scope="module")
def moon_link_design():
    return load_design(DESIGNS / "flexible_link_moon.yaml")


def round_sig(x: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits."""
    return round(x, digits - 1 - math.floor(math.log10(abs(x))))


def moon_dict(**overrides: str) -> dict:
    data = yaml.safe_load((SYSTEMS / "rigid_arm_moon.yaml").read_text())
    data["parameters"].update(overrides)
    return data


# ---------------------------------------------------------------- Tables 2-3
@pytest.mark.parametrize(
    ("name", "expected"),
    [("omega_e", 4.66), ("time_moon_over_earth", 4.66), ("torque_moon_over_earth", 28.46)],
)
def test_table3_time_scaling_and_scale_factors(earth_design, name, expected):
    """Omega_e, t_m/t_e and H_m/H_e match 4.66, 4.66, 28.46 within 1% (J_xx = 0.044 gives 4.638 and 28.41; the paper used J_1 ~ 0.0447)."""
    scales = earth_design.scales
    value = {
        "omega_e": earth_design.system2.value("Omega"),
        "time_moon_over_earth": 1 / scales.time,
        "torque_moon_over_earth": 1 / scales.torque,
    }[name]
    assert value == pytest.approx(expected, rel=1e-2)


def test_table3_omega_equals_frequency_scale(earth_design):
    """With Omega_m = 1 the designed Omega_e is the frequency scale, and time scales as its inverse (rel 1e-12, rounding)."""
    scales = earth_design.scales
    assert earth_design.system2.value("Omega") == pytest.approx(scales.factor(FREQUENCY), rel=1e-12)
    assert scales.time * scales.factor(FREQUENCY) == pytest.approx(1.0, rel=1e-12)


# name, printed value, SI -> printed unit factor, printed significant digits
TABLE3_PRINTED = [
    ("m1", 1.27, 1.0, 3),
    ("m2", 1.27, 1.0, 3),
    ("J1xx", 0.72, 1e4, 2),  # kg cm^2
    ("J2xx", 0.72, 1e4, 2),
    ("J1yy", 0.20, 1.0, 2),
    ("J2yy", 0.20, 1.0, 2),
    ("J1zz", 0.20, 1.0, 2),
    ("J2zz", 0.20, 1.0, 2),
    ("r1", 0.01, 1.0, 1),
    ("r2", 0.01, 1.0, 1),
    ("k1", 0.0075, 1.0, 2),
    ("M1", 0.25, 1.0, 2),
    ("M2", 0.13, 1.0, 2),
    ("Ih1", 0.0049, 1.0, 2),
    ("Ih2", 0.0049, 1.0, 2),
    ("g", 9.81, 1.0, 3),
]


@pytest.mark.parametrize(("name", "printed", "unit", "digits"), TABLE3_PRINTED)
def test_table3_parameters_to_printed_digits(earth_design, name, printed, unit, digits):
    """Designed Earth values rounded to Table 3's printed digits equal them (rounding: stricter than 2.5%; 1e-9 is float noise)."""
    value = earth_design.system2.value(name) * unit
    assert round_sig(value, digits) == pytest.approx(printed, rel=1e-9)


@pytest.mark.parametrize("name", ["l1", "l2"])
def test_table3_link_length_within_one_percent(earth_design, name):
    """l = 1.390 m vs printed 1.38 within 1%: the one value off in its last printed digit; the paper used J_1 = 0.0444 (next test)."""
    assert earth_design.system2.value(name) == pytest.approx(1.38, rel=1e-2)


def test_table3_link_length_with_paper_j1(earth_design):
    """With the paper's J_1 = 0.0444 kg m^2 the designed l rounds to the printed 1.38 (3 significant digits)."""
    moon = system_from_dict(moon_dict(J1xx="0.0444 kg*m^2", J2xx="0.0444 kg*m^2"))
    design = design_equivalent(moon, earth_design.fixed, "earth")
    assert round_sig(design.system2.value("l1"), 3) == pytest.approx(1.38, rel=1e-9)


@pytest.mark.parametrize(
    ("name", "expected"),
    [("m2", 1.0), ("J1xx", 1.0), ("J2xx", 1.0), ("M1", 0.2), ("M2", 0.1)],
)
def test_table2_exact_pi_groups(moon_arm, name, expected):
    """Pi_m, Pi_Jxx, Pi_M1, Pi_M2 are exact ratios of printed values, so they agree to 1e-12 (float rounding only)."""
    groups = {g.name: g.value for g in pi_groups(moon_arm)}
    assert groups[name] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("name", "expected"),
    [("J1yy", 2813.0), ("J2yy", 2813.0), ("J1zz", 2813.0), ("J2zz", 2813.0), ("Ih1", 67.5), ("Ih2", 67.5), ("g", 60.0737)],
)
def test_table2_rounded_pi_groups(moon_arm, name, expected):
    """Pi_Jyy, Pi_Jzz, Pi_Ih, Pi_G within 1.5%: the paper computed them with J_1 = 0.0444 / 0.0447, not Table 1's 0.044 (docs/paper_errata.md)."""
    groups = {g.name: g.value for g in pi_groups(moon_arm)}
    assert groups[name] == pytest.approx(expected, rel=1.5e-2)


def test_table2_pi_g_with_j1_0447():
    """With J_1 = 0.0447 (k_1 = 0.02730 m) Pi_G = g/(k_1 Omega^2) is the printed 60.0737 within 0.1% (docs/paper_errata.md)."""
    moon = system_from_dict(moon_dict(J1xx="0.0447 kg*m^2"))
    groups = {g.name: g.value for g in pi_groups(moon)}
    assert moon.value("k1") == pytest.approx(0.02730, rel=1e-3)
    assert groups["g"] == pytest.approx(60.0737, rel=1e-3)


@pytest.mark.parametrize(("name", "expected"), [("J1yy", 2813.0), ("Ih1", 67.5)])
def test_table2_inertia_groups_with_j1_0444(name, expected):
    """With J_1 = 0.0444, Pi_Jyy = 125.02/0.0444 and Pi_Ih = 3/0.0444 come within 0.2% of the printed 2813 and 67.5."""
    moon = system_from_dict(moon_dict(J1xx="0.0444 kg*m^2"))
    groups = {g.name: g.value for g in pi_groups(moon)}
    assert groups[name] == pytest.approx(expected, rel=2e-3)


def test_table2_forms(moon_arm):
    """The written forms of Table 2 (default base m1, k1, Omega): J/(m1 k1^2) and g/(k1 Omega^2)."""
    forms = {g.name: g.form for g in pi_groups(moon_arm)}
    assert forms["J1yy"] == "J1yy / (m1 k1^2)"
    assert forms["M1"] == "M1 / m1"
    assert forms["g"] == "g / (k1 Omega^2)"


# ---------------------------------------------------------------- Tables 5-6
@pytest.mark.parametrize(
    ("name", "expected", "si_factor"),
    [
        ("l", 5.70, 1.0),
        ("d", 0.057, 1.0),
        ("Omega", 0.171, 1.0),
        ("Ix", 88.1, 1e8),  # cm^4
        ("Iy", 88.1, 1e8),
        ("Ih1", 556.2, 1.0),
        ("Ih2", 556.2, 1.0),
    ],
)
def test_table6_parameters(moon_link_design, name, expected, si_factor):
    """The designed Moon link matches Table 6 (l, d, Omega, I, I_h) within 0.5% (the table rounds to 3-4 digits)."""
    assert moon_link_design.system2.value(name) * si_factor == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize(("gain", "expected"), [("Kp", 162.57), ("Kd", 190.19)])
def test_table6_pd_gains(moon_link_design, gain, expected):
    """The PD gains scaled by Eq. (32) match Table 6's 162.57 and 190.19 within 0.5% (printed to 5 digits; paper inputs rounded)."""
    (q,) = moon_link_design.system2.controller.gains[gain]
    assert q.value == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize(("name", "expected"), [("time", 5.85), ("length", 5.70), ("torque", 32.51)])
def test_table6_scale_factors(moon_link_design, name, expected):
    """Scale factors moon/earth (system2/system1) for time, length, torque are 5.85, 5.70, 32.51 within 0.5% (printed to 3-4 digits)."""
    assert getattr(moon_link_design.scales, name) == pytest.approx(expected, rel=5e-3)


# Table 4 prints I_x = 0.083 cm^4, i.e. d^4/12 rounded; Table 5's 8.3e-10 is that rounded value over l^4.
@pytest.mark.parametrize(
    ("name", "expected"),
    [("E", 2.56e7), ("g", 9.81), ("Ih1", 1.85e-4), ("Ih2", 1.85e-4), ("Ix", 8.3e-10), ("Iy", 8.3e-10)],
)
def test_table5_pi_groups(earth_link, name, expected):
    """Table 5 within 0.5%: Pi_E = E/(rho_v l^2 Omega^2) = 2.56e7 (not the printed 2.56e11), Pi_G = g/(l Omega^2), Pi_Ix = d^4/12."""
    groups = {g.name: g.value for g in pi_groups(earth_link)}
    assert groups[name] == pytest.approx(expected, rel=5e-3)


def test_table5_pi_e_form(earth_link):
    """Pi_E is written E / (rho_v l^2 Omega^2) in the default flexible base (rho_v, l, Omega)."""
    forms = {g.name: g.form for g in pi_groups(earth_link)}
    assert forms["E"] == "E / (rho_v l^2 Omega^2)"
    assert forms["g"] == "g / (l Omega^2)"


@pytest.mark.parametrize(("gain", "expected", "omega_power"), [("Kp", 18.519, 2), ("Kd", 3.704, 1)])
def test_table5_pd_gain_pi_groups(earth_link, gain, expected, omega_power):
    """Pi_Kp = Kp/(m l^2 Omega^2), Pi_Kd = Kd/(m l^2 Omega) with link mass m = 0.27 kg: 18.519 and 3.704 to 1e-4 (printed to 5 digits)."""
    base = system_base(earth_link, ("m", "l", "Omega"))
    (q,) = earth_link.controller.gains[gain]
    exps = base.exponents(q.dimension)
    pi = q.value / base.reference(exps)
    assert pi == pytest.approx(expected, rel=1e-4)
    mass, length, omega = (earth_link.value(n) for n in ("m", "l", "Omega"))
    assert mass == pytest.approx(0.27, rel=1e-12)
    assert pi == pytest.approx(q.value / (mass * length**2 * omega**omega_power), rel=1e-12)


def test_table5_pd_pi_groups_via_audit(earth_link):
    """audit_controllers with base (m, l, Omega) reports the same Table-5 gain pi groups (rel 1e-4, printed to 5 digits)."""
    moon = load_system(SYSTEMS / "flexible_link_moon_published.yaml")
    rows = {r.gain: r for r in audit_controllers(earth_link, moon, base=("m", "l", "Omega"))}
    assert rows["Kp"].pi1 == pytest.approx(18.519, rel=1e-4)
    assert rows["Kd"].pi1 == pytest.approx(3.704, rel=1e-4)


def test_table5_link_mass_base_pi_groups(earth_link):
    """With base (m, l, Omega) the modulus and hub groups are still defined: Pi_Ih = Ih/(m l^2) = 0.5/0.27 (rel 1e-12)."""
    groups = {g.name: g.value for g in pi_groups(earth_link, base=("m", "l", "Omega"))}
    assert groups["Ih1"] == pytest.approx(0.5 / 0.27, rel=1e-12)


# ------------------------------------------------------------------ Sec. VI.C
def _with_friction(system, cv: str) -> dict:
    data = system.to_dict()
    data["parameters"].update(cv1=cv, cv2=cv)
    return data


def test_sec6c_friction_pi_group(earth_design):
    """Pi_cv = cv/(m1 k1^2 Omega) = 1.49e5 for cv = 50 kg m^2/s on the designed Earth arm, within 1% (1.497e5 with J_xx = 0.044)."""
    earth = system_from_dict(_with_friction(earth_design.system2, "50 kg*m^2/s"))
    groups = {g.name: g for g in pi_groups(earth)}
    assert groups["cv1"].form == "cv1 / (m1 k1^2 Omega)"
    assert groups["cv1"].value == pytest.approx(1.49e5, rel=1e-2)
    expected = 50 / (earth.value("m1") * earth.value("k1") ** 2 * earth.value("Omega"))
    assert groups["cv2"].value == pytest.approx(expected, rel=1e-12)


def test_sec6c_moon_friction(earth_design):
    """Designing the Moon arm back from the Earth arm with friction needs cv = 6630 kg m^2/s, within 1% (6590 from J_xx = 0.044)."""
    earth = system_from_dict(_with_friction(earth_design.system2, "50 kg*m^2/s"))
    fixed = {k: parse_quantity(v) for k, v in {"g": "1.64 m/s^2", "m1": "60 kg", "J1xx": "0.044 kg*m^2"}.items()}
    moon = design_equivalent(earth, fixed, "moon").system2
    for j in (1, 2):
        assert moon.value(f"cv{j}") == pytest.approx(6630, rel=1e-2)
    assert moon.value("Omega") == pytest.approx(1.0, rel=1e-12)


def test_sec6c_injected_errors_break_exactly_those_groups(earth_design, moon_arm):
    """Sec. VI.C errors (m2 +50%, J_yy +100%, M1 +50%, Ih2 +75%, cv kept at 50) change exactly those pi groups (rtol 1e-9).

    J_zz gets the same +100% as J_yy: J_yy alone doubled breaks the principal-inertia triangle inequality
    (J_xx + J_zz >= J_yy) that system files enforce, so the paper's example is only physical for a rod.
    """
    earth = system_from_dict(_with_friction(earth_design.system2, "50 kg*m^2/s"))
    p = moon_arm.parameters
    errors = {"m2": 1.5, "J1yy": 2.0, "J2yy": 2.0, "J1zz": 2.0, "J2zz": 2.0, "M1": 1.5, "Ih2": 1.75}
    data = moon_dict(**{k: f"{p[k].value * f!r} {'kg' if k[0] in 'mM' else 'kg*m^2'}" for k, f in errors.items()})
    data["parameters"].update(cv1="50 kg*m^2/s", cv2="50 kg*m^2/s")
    moon = system_from_dict(data)
    broken = {m.name for m in differing_groups(earth, moon)}
    assert broken == {*errors, "cv1", "cv2"}


# ------------------------------------------------------- controller audit
@pytest.fixture(scope="module")
def rigid_audit(moon_arm):
    earth_pub = load_system(SYSTEMS / "rigid_arm_earth_published.yaml")
    return earth_pub, {r.gain: r for r in audit_controllers(moon_arm, earth_pub)}


@pytest.mark.parametrize(("gain", "omega_power"), [("lambda", 1), ("K", 2), ("Delta", 1)])
def test_audit_required_earth_gains_follow_eq31(moon_arm, rigid_audit, gain, omega_power):
    """Required Earth gain = Moon gain (Omega_e/Omega_m)^p with p = 1, 2, 1 (Eq. 31: lambda/Omega, K/Omega^2, Delta/Omega), to 1e-12."""
    earth_pub, rows = rigid_audit
    (q_moon,) = moon_arm.controller.gains[gain]
    ratio = earth_pub.value("Omega") / moon_arm.value("Omega")
    assert rows[gain].required2 == pytest.approx(q_moon.value * ratio**omega_power, rel=1e-12)
    assert rows[gain].pi1 == pytest.approx(q_moon.value / moon_arm.value("Omega") ** omega_power, rel=1e-12)


@pytest.mark.parametrize(("gain", "notes_value"), [("lambda", 8.2), ("Delta", 0.14)])
def test_audit_required_gains_match_notes(rigid_audit, gain, notes_value):
    """docs/paper_errata.md: Pi_lambda = 1.76 and Pi_Delta = 0.03 imply Earth gains 8.2 and 0.14 at Omega_e = 4.66 (1%: the errata round to 2 digits)."""
    _, rows = rigid_audit
    assert rows[gain].required2 == pytest.approx(notes_value, rel=1e-2)


@pytest.mark.parametrize(("gain", "table2_pi"), [("lambda", 1.76), ("Delta", 0.03)])
def test_audit_moon_gain_pi_groups_match_table2(rigid_audit, gain, table2_pi):
    """With Omega_m = 1 the Moon gains' pi groups are Table 2's Pi_lambda = 1.76 and Pi_Delta = 0.03 (rel 1e-12)."""
    _, rows = rigid_audit
    assert rows[gain].pi1 == pytest.approx(table2_pi, rel=1e-12)


def test_audit_moon_k_contradicts_table2(rigid_audit):
    """Table 1's K = 10 gives Pi_K = 10, not Table 2's 0.31 (NOTES: the tables disagree): required Earth K is 10*4.66^2 (rel 1e-12)."""
    earth_pub, rows = rigid_audit
    assert rows["K"].pi1 == pytest.approx(10.0, rel=1e-12)
    assert rows["K"].required2 == pytest.approx(10 * earth_pub.value("Omega") ** 2, rel=1e-12)
    assert 0.31 * 4.66**2 == pytest.approx(6.7, rel=1e-2)  # NOTES' Earth K from Pi_K = 0.31


@pytest.mark.parametrize("gain", ["lambda", "K", "Delta"])
def test_audit_rigid_published_gains_break_equivalence(rigid_audit, gain):
    """Each published Earth sliding-mode gain (10, 10, 0.17) misses the required value by more than the 1% audit tolerance."""
    _, rows = rigid_audit
    assert rows[gain].relative_error > 1e-2


@pytest.mark.parametrize("gain", ["lambda", "K", "Delta"])
def test_audit_designed_earth_gains_are_equivalent(moon_arm, earth_design, gain):
    """The gains design scales onto the Earth arm pass the audit exactly (rel 1e-12), and follow Eq. 31 with the designed Omega_e ~ 4.64."""
    (row,) = [r for r in audit_controllers(moon_arm, earth_design.system2) if r.gain == gain]
    assert row.relative_error < 1e-12
    p = {"lambda": 1, "K": 2, "Delta": 1}[gain]
    assert row.required2 == pytest.approx(row.value1 * earth_design.system2.value("Omega") ** p, rel=1e-12)


@pytest.mark.parametrize("gain", ["Kp", "Kd"])
def test_audit_flexible_published_gains_pass(earth_link, gain):
    """Table 6's printed PD gains are the Eq. 32 scaling of Table 4's within the audit's 1% (printed values are rounded)."""
    moon = load_system(SYSTEMS / "flexible_link_moon_published.yaml")
    (row,) = [r for r in audit_controllers(earth_link, moon) if r.gain == gain]
    assert row.relative_error < 1e-2


@pytest.mark.parametrize(
    ("system1", "system2", "exit_code"),
    [
        ("flexible_link_earth.yaml", "flexible_link_moon_published.yaml", 0),
        ("rigid_arm_moon.yaml", "rigid_arm_earth_published.yaml", 1),
        ("rigid_arm_moon.yaml", "rigid_arm_earth.yaml", 0),
    ],
)
def test_audit_cli_exit_codes(capsys, system1, system2, exit_code):
    """`equiv-bench audit` exits 0 when every gain is within 1%, 1 when some gain breaks equivalence."""
    rc = main(["audit", str(SYSTEMS / system1), str(SYSTEMS / system2)])
    out = capsys.readouterr().out
    assert rc == exit_code
    assert ("BREAKS" in out) == (exit_code == 1)
