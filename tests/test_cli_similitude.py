"""`equiv-bench pi-groups | design | audit` on the shipped inputs, and the committed designed systems."""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import pytest

from equiv_bench.cli import main
from equiv_bench.similitude.design import load_design
from equiv_bench.similitude.pi_groups import pi_groups
from equiv_bench.similitude.system import System, load_system
from equiv_bench.similitude.units import parse_quantity

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "experiments" / "systems"
DESIGNS = ROOT / "experiments" / "designs"
MOON = SYSTEMS / "rigid_arm_moon.yaml"
RIGID_DESIGN = DESIGNS / "rigid_arm_earth.yaml"
FLEX_DESIGN = DESIGNS / "flexible_link_moon.yaml"

#: committed system file -> the design file that produces it
COMMITTED = [(SYSTEMS / "rigid_arm_earth.yaml", RIGID_DESIGN), (SYSTEMS / "flexible_link_moon.yaml", FLEX_DESIGN)]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def assert_same_system(a: System, b: System, rtol: float = 1e-15) -> None:
    """Same kind, parameter names, dimensions, base, options and controller; values equal to ``rtol``."""
    assert a.kind == b.kind
    assert a.parameters.keys() == b.parameters.keys()
    for name, qa in a.parameters.items():
        qb = b.parameters[name]
        assert qa.dimension == qb.dimension, name
        assert math.isclose(qa.value, qb.value, rel_tol=rtol, abs_tol=0.0) or qa.value == qb.value == 0, (name, qa.value, qb.value)
    assert a.base == b.base
    assert a.options == b.options
    assert (a.controller is None) == (b.controller is None)
    if a.controller is not None:
        assert a.controller.kind == b.controller.kind
        assert a.controller.gains.keys() == b.controller.gains.keys()
        for gain, qs in a.controller.gains.items():
            for qa, qb in zip(qs, b.controller.gains[gain], strict=True):
                assert qa.dimension == qb.dimension
                assert math.isclose(qa.value, qb.value, rel_tol=rtol, abs_tol=0.0), (gain, qa.value, qb.value)


# ------------------------------------------------------------------ pi-groups
def test_pi_groups_table(capsys):
    """The text table of Table 2 lists Pi_g and the form 'J1yy / (m1 k1^2)', and names the base."""
    rc, out, err = run(capsys, "pi-groups", MOON)
    assert rc == 0 and err == ""
    assert "Pi_g " in out
    assert "J1yy / (m1 k1^2)" in out
    assert "g / (k1 Omega^2)" in out
    assert out.startswith("moon_arm (rigid_arm); base: m1 = 60.0 kg, k1 = ")


def test_pi_groups_json(capsys):
    """--json parses; exponents are strings of fractions; values equal pi_groups() exactly (JSON floats round-trip)."""
    rc, out, _ = run(capsys, "pi-groups", MOON, "--json")
    assert rc == 0
    data = json.loads(out)
    assert data["system"] == "moon_arm"
    assert list(data["base"]) == ["m1", "k1", "Omega"]
    expected = {g.name: g for g in pi_groups(load_system(MOON))}
    assert {g["parameter"] for g in data["groups"]} == set(expected)
    for g in data["groups"]:
        assert g["name"] == f"Pi_{g['parameter']}"
        assert all(isinstance(e, str) for e in g["exponents"])
        assert tuple(Fraction(e) for e in g["exponents"]) == expected[g["parameter"]].exponents
        assert g["value"] == expected[g["parameter"]].value
        assert g["form"] == expected[g["parameter"]].form


def test_pi_groups_json_fractional_exponents(capsys):
    """With --base m1,J1xx,Omega a length needs sqrt(J1xx/m1): exponents '-1/2', '1/2', and form 'l1 m1^(1/2) / J1xx^(1/2)'."""
    rc, out, _ = run(capsys, "pi-groups", MOON, "--base", "m1,J1xx,Omega", "--json")
    assert rc == 0
    groups = {g["parameter"]: g for g in json.loads(out)["groups"]}
    assert groups["l1"]["exponents"] == ["-1/2", "1/2", "0"]
    assert groups["l1"]["form"] == "l1 m1^(1/2) / J1xx^(1/2)"
    assert groups["k1"]["value"] == pytest.approx(1.0, rel=1e-12)  # k1 = sqrt(J1xx/m1) by definition; rounding only


def test_pi_groups_flexible_json(capsys):
    """The flexible link's default base is (rho_v, l, Omega); Pi_E's exponents are '1', '2', '2' (E / (rho_v l^2 Omega^2))."""
    rc, out, _ = run(capsys, "pi-groups", SYSTEMS / "flexible_link_earth.yaml", "--json")
    assert rc == 0
    data = json.loads(out)
    assert list(data["base"]) == ["rho_v", "l", "Omega"]
    groups = {g["parameter"]: g for g in data["groups"]}
    assert groups["E"]["exponents"] == ["1", "2", "2"]


# --------------------------------------------------------------------- design
def test_design_text(capsys):
    """The text output of `design` has the parameter table and the named scale factors."""
    rc, out, err = run(capsys, "design", RIGID_DESIGN)
    assert rc == 0 and err == ""
    assert "system 1: moon_arm    system 2: earth_arm" in out
    for word in ("time", "length", "mass", "torque", "lambda (system 1's gains, Eq. 27)"):
        assert word in out


@pytest.mark.parametrize("design_file", [RIGID_DESIGN, FLEX_DESIGN])
def test_design_json_scales(capsys, design_file):
    """`design --json` carries both systems, the fixed values and the scales, equal to load_design's to the last bit."""
    rc, out, _ = run(capsys, "design", design_file, "--json")
    assert rc == 0
    data = json.loads(out)
    design = load_design(design_file)
    assert set(data) >= {"system1", "system2", "fixed", "scales", "pi_groups"}
    s21, s12 = data["scales"]["system2_over_system1"], data["scales"]["system1_over_system2"]
    for name in ("time", "length", "mass", "torque"):
        assert s21[name] == getattr(design.scales, name)
        assert s12[name] == pytest.approx(1 / s21[name], rel=1e-15)  # one division
    assert data["fixed"] == {k: q.text for k, q in design.fixed.items()}


def test_design_json_extra_factor(capsys):
    """--factor 'N*m*s' adds the scale of that unit's dimension (M L^2 T^-1) to both directions (rel 1e-15: one division)."""
    rc, out, _ = run(capsys, "design", RIGID_DESIGN, "--json", "--factor", "N*m*s")
    assert rc == 0
    scales = json.loads(out)["scales"]
    expected = load_design(RIGID_DESIGN).scales.factor(parse_quantity("1 N*m*s").dimension)
    assert scales["system2_over_system1"]["N*m*s"] == expected
    assert scales["system1_over_system2"]["N*m*s"] == pytest.approx(1 / expected, rel=1e-15)


@pytest.mark.parametrize("design_file", [RIGID_DESIGN, FLEX_DESIGN])
def test_design_write_round_trip(tmp_path, capsys, design_file):
    """`design --write PATH` writes a system file that loads back with the designed values (rel 1e-15: repr digits are exact)."""
    target = tmp_path / "designed.yaml"
    rc, out, _ = run(capsys, "design", design_file, "--write", target)
    assert rc == 0
    assert f"wrote {target}" in out
    loaded = load_system(target)
    design = load_design(design_file)
    assert loaded.name == design.system2.name
    assert_same_system(loaded, design.system2)


def test_design_write_refuses_to_overwrite(tmp_path, capsys):
    """Writing over an existing file without --force exits 2 with one stderr line, and leaves the file byte for byte as it was."""
    target = tmp_path / "existing.yaml"
    target.write_text("# precious\n")
    rc, out, err = run(capsys, "design", RIGID_DESIGN, "--write", target)
    assert rc == 2
    assert err.count("\n") == 1 and str(target) in err and "--force" in err
    assert "Traceback" not in err
    assert target.read_text() == "# precious\n"
    assert out == ""


def test_design_write_force_overwrites(tmp_path, capsys):
    """With --force the existing file is replaced by the designed system (values rel 1e-15)."""
    target = tmp_path / "existing.yaml"
    target.write_text("# old\n")
    rc, _, _ = run(capsys, "design", RIGID_DESIGN, "--write", target, "--force")
    assert rc == 0
    assert_same_system(load_system(target), load_design(RIGID_DESIGN).system2)


@pytest.mark.parametrize(("committed", "design_file"), COMMITTED, ids=[c[0].name for c in COMMITTED])
def test_committed_designed_systems_are_current(tmp_path, capsys, committed, design_file):
    """Staleness check: the committed system file equals what `design --write` produces now (rel 1e-15, repr digits)."""
    fresh = tmp_path / committed.name
    rc, _, _ = run(capsys, "design", design_file, "--write", fresh)
    assert rc == 0
    assert_same_system(load_system(committed), load_system(fresh))
    assert load_system(committed).name == load_system(fresh).name


@pytest.mark.parametrize(("committed", "design_file"), COMMITTED, ids=[c[0].name for c in COMMITTED])
def test_design_output_points_at_committed_file(committed, design_file):
    """The design file's `output` is the committed system file (so `design --write` would refresh exactly that file)."""
    assert load_design(design_file).output.resolve() == committed.resolve()


# ---------------------------------------------------------------------- audit
def test_audit_json(capsys):
    """`audit --json` reports every gain with its verdict; the rigid published gains all break equivalence (exit 1)."""
    rc, out, _ = run(capsys, "audit", MOON, SYSTEMS / "rigid_arm_earth_published.yaml", "--json")
    assert rc == 1
    data = json.loads(out)
    assert data["rtol"] == 1e-2
    assert {g["gain"]: g["breaks_equivalence"] for g in data["gains"]} == {"lambda": True, "K": True, "Delta": True}


def test_audit_rtol_option(capsys):
    """A loose --rtol of 100 lets even the inconsistent rigid gains pass (exit 0): the verdict is relative error > rtol."""
    rc, out, _ = run(capsys, "audit", MOON, SYSTEMS / "rigid_arm_earth_published.yaml", "--rtol", "100")
    assert rc == 0
    assert "0 of 3 gains break equivalence" in out
