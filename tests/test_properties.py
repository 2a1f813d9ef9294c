"""Property tests of the similitude core: random arms and links, random fixed quantities.

Systems are built the way users write them (system_from_dict with unit strings), with values
spread over several decades. 1e-12 relative is the tolerance throughout: design works in
logarithms and products of a few dozen floats, so rounding stays near 1e-14.
"""

from __future__ import annotations

import math
from fractions import Fraction

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from equiv_bench.similitude.design import design_equivalent
from equiv_bench.similitude.pi_groups import pi_groups, rank
from equiv_bench.similitude.system import System, system_from_dict
from equiv_bench.similitude.units import Quantity

RTOL = 1e-12
SETTINGS = settings(deadline=None, max_examples=50, suppress_health_check=[HealthCheck.too_slow])

# unit spellings and their factor to SI, per kind of quantity
UNITS = {
    "mass": [("kg", 1.0), ("g", 1e-3)],
    "length": [("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("km", 1e3)],
    "inertia": [("kg*m^2", 1.0), ("g*cm^2", 1e-7), ("kg*cm^2", 1e-4)],
    "accel": [("m/s^2", 1.0), ("cm/s^2", 1e-2)],
    "freq": [("1/s", 1.0), ("Hz", 1.0), ("rad/s", 1.0), ("1/min", 1 / 60)],
    "friction": [("kg*m^2/s", 1.0), ("N*m*s/rad", 1.0)],
    "torque": [("N*m", 1.0), ("N*m/rad", 1.0)],
    "volume_density": [("kg/m^3", 1.0), ("g/cm^3", 1e3)],
    "linear_density": [("kg/m", 1.0), ("g/cm", 0.1)],
    "area": [("m^2", 1.0), ("cm^2", 1e-4)],
    "modulus": [("Pa", 1.0), ("MPa", 1e6), ("GPa", 1e9)],
    "area_moment": [("m^4", 1.0), ("cm^4", 1e-8), ("mm^4", 1e-12)],
    "viscosity": [("Pa*s", 1.0)],
    "per_s": [("1/s", 1.0)],
    "per_s2": [("1/s^2", 1.0)],
}


def decades(lo: float = -3, hi: float = 3) -> st.SearchStrategy[float]:
    """Positive SI magnitudes spread evenly in log over [10^lo, 10^hi]."""
    return st.floats(min_value=lo, max_value=hi, allow_nan=False).map(lambda x: 10.0**x)


@st.composite
def quantity_text(draw, kind: str, lo: float = -3, hi: float = 3, zero: bool = False) -> str:
    """A value with a unit, e.g. '12.5 g*cm^2', whose SI value lies in [10^lo, 10^hi] (or is 0)."""
    unit, factor = draw(st.sampled_from(UNITS[kind]))
    if zero and draw(st.integers(0, 4)) == 0:
        return f"0 {unit}"
    return f"{draw(decades(lo, hi)) / factor!r} {unit}"


@st.composite
def principal_inertias(draw, i: int) -> dict[str, str]:
    """J_xx, J_yy, J_zz of a real body: sums of positive second moments, so each is at most the sum of the others."""
    a, b, c = (draw(decades()) for _ in range(3))
    unit, factor = draw(st.sampled_from(UNITS["inertia"]))
    return {f"J{i}xx": f"{(b + c) / factor!r} {unit}", f"J{i}yy": f"{(a + c) / factor!r} {unit}", f"J{i}zz": f"{(a + b) / factor!r} {unit}"}


@st.composite
def rigid_arms(draw) -> System:
    """A valid rigid arm of 1-4 links, optional COM offsets, radii, friction, torque limits and a sliding-mode controller."""
    n = draw(st.integers(1, 4))
    p: dict[str, str] = {}
    for i in range(1, n + 1):
        p[f"m{i}"] = draw(quantity_text("mass"))
        p.update(draw(principal_inertias(i)))
        p[f"l{i}"] = draw(quantity_text("length"))
        if draw(st.booleans()):
            p[f"lc{i}"] = draw(quantity_text("length", zero=True))
        if draw(st.booleans()):
            p[f"r{i}"] = draw(quantity_text("length"))
        p[f"M{i}"] = draw(quantity_text("mass", zero=True))
        p[f"Ih{i}"] = draw(quantity_text("inertia", zero=True))
        if draw(st.booleans()):
            p[f"cv{i}"] = draw(quantity_text("friction", zero=True))
        if draw(st.booleans()):
            p[f"tau_max{i}"] = draw(quantity_text("torque"))
    p["g"] = draw(quantity_text("accel", -1, 2))
    p["Omega"] = draw(quantity_text("freq", -2, 2))
    data: dict = {"kind": "rigid_arm", "name": "arm", "parameters": p, "options": {"J1": draw(st.sampled_from(["J1xx", "J1yy", "J1zz"]))}}
    if draw(st.booleans()):
        data["controller"] = {
            "kind": "sliding_mode",
            "gains": {
                "lambda": [draw(quantity_text("per_s")) for _ in range(n)],
                "K": draw(quantity_text("per_s2")),
                "Delta": [draw(quantity_text("per_s")) for _ in range(n)],
            },
        }
    return system_from_dict(data)


@st.composite
def flexible_links(draw) -> System:
    """A valid flexible link: rho_v with d or A, or a linear density rho; optional torsion and damping; PD gains."""
    p: dict[str, str] = {"l": draw(quantity_text("length"))}
    density = draw(st.sampled_from(["rho_v+d", "rho_v+A", "rho"]))
    if density == "rho":
        p["rho"] = draw(quantity_text("linear_density"))
    else:
        p["rho_v"] = draw(quantity_text("volume_density", 1, 5))
        p["d" if density == "rho_v+d" else "A"] = draw(quantity_text("length" if density == "rho_v+d" else "area", -4, 0))
    p["E"] = draw(quantity_text("modulus", 6, 12))
    p["Ix"] = draw(quantity_text("area_moment", -12, -4))
    p["Iy"] = draw(quantity_text("area_moment", -12, -4))
    p["Ih1"] = draw(quantity_text("inertia", zero=True))
    p["Ih2"] = draw(quantity_text("inertia", zero=True))
    if draw(st.booleans()):
        p["G"] = draw(quantity_text("modulus", 6, 12))
        p["Jt"] = draw(quantity_text("area_moment", -12, -4))
    if draw(st.booleans()):
        p["eta"] = draw(quantity_text("viscosity", zero=True))
    p["g"] = draw(quantity_text("accel", -1, 2))
    p["Omega"] = draw(quantity_text("freq", -2, 2))
    data: dict = {"kind": "flexible_link", "name": "link", "parameters": p, "options": {"segments": draw(st.integers(1, 20))}}
    if draw(st.booleans()):
        data["controller"] = {"kind": "pd", "gains": {"Kp": draw(quantity_text("torque")), "Kd": draw(quantity_text("friction"))}}
    return system_from_dict(data)


systems = st.one_of(rigid_arms(), flexible_links())


def independent_choice(data, system: System, k: int = 3) -> list[str]:
    """k dimensionally independent, nonzero quantities of ``system``, chosen at random (greedy over a random order)."""
    quantities = system.quantities()
    names = [n for n, (v, _) in quantities.items() if v > 0]
    chosen: list[str] = []
    for name in data.draw(st.permutations(names)):
        if rank([quantities[c][1] for c in [*chosen, name]]) == len(chosen) + 1:
            chosen.append(name)
            if len(chosen) == k:
                return chosen
    raise AssertionError(f"no {k} independent quantities in {sorted(names)}")


def random_fix(data, system: System) -> dict[str, Quantity]:
    """Random positive values (10^-4 .. 10^4 times system 1's) for 3 independent quantities of the system to design."""
    quantities = system.quantities()
    fixed = {}
    for name in independent_choice(data, system):
        value, dim = quantities[name]
        v = value * data.draw(decades(-4, 4), label=f"factor for {name}")
        fixed[name] = Quantity(v, dim, repr(v))
    return fixed


def close(a: float, b: float, rtol: float = RTOL) -> bool:
    return math.isclose(a, b, rel_tol=rtol, abs_tol=0.0)


# ------------------------------------------------------------------ properties
@SETTINGS
@given(system=systems, data=st.data())
def test_designed_system_has_the_same_pi_groups(system, data):
    """Every pi group (parameters and derived k1, rho, m) of the designed system equals system 1's to 1e-12 relative."""
    design = design_equivalent(system, random_fix(data, system), "designed")
    g1 = {g.name: g.value for g in pi_groups(system)}
    g2 = {g.name: g.value for g in pi_groups(design.system2)}
    assert g1.keys() == g2.keys()
    for name, v1 in g1.items():
        assert close(g2[name], v1), (name, v1, g2[name])


@SETTINGS
@given(system=systems, data=st.data())
def test_fixed_quantities_are_honoured(system, data):
    """The designed system has exactly the fixed values (1e-12 relative; base variables are recovered through exp/log)."""
    fixed = random_fix(data, system)
    design = design_equivalent(system, fixed, "designed")
    for name, q in fixed.items():
        assert close(design.system2.value(name), q.value), name


@SETTINGS
@given(system=systems, data=st.data())
def test_designing_twice_composes(system, data):
    """Designing 1 -> 2 -> 3 gives the same time, length, mass and torque scales as 1 -> 3 directly (ScaleFactors.then, 1e-12)."""
    d12 = design_equivalent(system, random_fix(data, system), "two")
    fix3 = random_fix(data, d12.system2)
    d23 = design_equivalent(d12.system2, fix3, "three")
    d13 = design_equivalent(system, fix3, "three")
    chained = d12.scales.then(d23.scales)
    for name in ("time", "length", "mass", "torque"):
        assert close(getattr(chained, name), getattr(d13.scales, name)), name
    for name, q in d13.system2.parameters.items():
        assert close(d23.system2.parameters[name].value, q.value) or q.value == d23.system2.parameters[name].value == 0, name


@SETTINGS
@given(system=systems, data=st.data())
def test_scale_factors_inverse(system, data):
    """A design followed by its inverse scales is the identity on every named dimension (1e-12)."""
    scales = design_equivalent(system, random_fix(data, system), "two").scales
    identity = scales.then(scales.inverse())
    for name in ("time", "length", "mass", "torque"):
        assert close(getattr(identity, name), 1.0), name


@SETTINGS
@given(system=systems, data=st.data())
def test_pi_group_exponents_are_fractions(system, data):
    """Exponents of every pi group are exact fractions.Fraction, for the default base and a random independent base."""
    for base in (None, independent_choice(data, system)):
        groups = pi_groups(system, base)
        assert groups
        for g in groups:
            assert len(g.exponents) == 3
            assert all(isinstance(e, Fraction) for e in g.exponents), g


@SETTINGS
@given(system=systems, data=st.data())
def test_pi_groups_do_not_depend_on_the_base_used_to_design(system, data):
    """Pi groups in a random independent base are also invariant under a design done in the default base (1e-12)."""
    base = independent_choice(data, system)
    design = design_equivalent(system, random_fix(data, system), "designed")
    g1 = {g.name: g.value for g in pi_groups(system, base)}
    g2 = {g.name: g.value for g in pi_groups(design.system2, base)}
    for name, v1 in g1.items():
        assert close(g2[name], v1) or v1 == g2[name] == 0, (name, v1, g2[name])


@SETTINGS
@given(system=systems, data=st.data())
def test_parameters_scale_by_their_dimension(system, data):
    """Every parameter and controller gain of system 2 is p1 * scales.factor(dim(p)) to 1e-12 (zeros stay zero)."""
    design = design_equivalent(system, random_fix(data, system), "designed")
    s2 = design.system2
    for name, q1 in system.parameters.items():
        expected = q1.value * design.scales.factor(q1.dimension)
        assert close(s2.parameters[name].value, expected) or expected == s2.parameters[name].value == 0, name
        assert s2.parameters[name].dimension == q1.dimension
    if system.controller is not None:
        for gain, qs in system.controller.gains.items():
            for q1, q2 in zip(qs, s2.controller.gains[gain], strict=True):
                assert close(q2.value, q1.value * design.scales.factor(q1.dimension)), gain
