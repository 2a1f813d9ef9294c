"""Bad input: one line on stderr naming file, key, value and what was expected; exit 2; no traceback."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from equiv_bench.cli import main

ROOT = Path(__file__).resolve().parents[1]
SYSTEMS = ROOT / "experiments" / "systems"
MOON = SYSTEMS / "rigid_arm_moon.yaml"
FLEX = SYSTEMS / "flexible_link_earth.yaml"
EARTH_PUBLISHED = SYSTEMS / "rigid_arm_earth_published.yaml"


def write(path: Path, data: dict | str) -> Path:
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def moon(**changes) -> dict:
    """Table 1's Moon arm as a mapping, with parameters replaced (value None deletes)."""
    data = yaml.safe_load(MOON.read_text())
    for k, v in changes.items():
        if v is None:
            del data["parameters"][k]
        else:
            data["parameters"][k] = v
    return data


def renamed(old: str, new: str) -> dict:
    data = moon()
    data["parameters"] = {(new if k == old else k): v for k, v in data["parameters"].items()}
    return data


def with_top(data: dict, **top) -> dict:
    return {**data, **top}


def flex(**top) -> dict:
    return {**yaml.safe_load(FLEX.read_text()), **top}


def design(fix: dict, **top) -> dict:
    return {"system": "moon.yaml", "name": "earth", "fix": fix, **top}


GOOD_FIX = {"g": "9.81 m/s^2", "m1": "1.27 kg", "J1xx": "0.72 kg*cm^2"}


def pi_groups_of(data: dict | str, *extra: str) -> Callable[[Path], tuple[list[str], str]]:
    def build(tmp: Path) -> tuple[list[str], str]:
        return ["pi-groups", str(write(tmp / "system.yaml", data)), *extra], "system.yaml"

    return build


def design_of(data: dict | str, *extra: str) -> Callable[[Path], tuple[list[str], str]]:
    def build(tmp: Path) -> tuple[list[str], str]:
        shutil.copy(MOON, tmp / "moon.yaml")
        return ["design", str(write(tmp / "design.yaml", data)), *extra], "design.yaml"

    return build


def audit_of(data1: dict, path2: Path = EARTH_PUBLISHED) -> Callable[[Path], tuple[list[str], str]]:
    def build(tmp: Path) -> tuple[list[str], str]:
        return ["audit", str(write(tmp / "system.yaml", data1)), str(path2)], "system.yaml"

    return build


def named(builder: Callable[[Path], tuple[list[str], str]], file_name: str) -> Callable[[Path], tuple[list[str], str]]:
    """The same command, but the error is expected to name ``file_name`` (an argument, or the other file)."""

    def build(tmp: Path) -> tuple[list[str], str]:
        return builder(tmp)[0], file_name

    return build


def no_controller() -> dict:
    data = moon()
    del data["controller"]
    return data


def empty_gain() -> dict:
    data = moon()
    data["controller"]["gains"]["K"] = []
    return data


def missing_file(tmp: Path) -> tuple[list[str], str]:
    return ["pi-groups", str(tmp / "nope.yaml")], "nope.yaml"


def directory(tmp: Path) -> tuple[list[str], str]:
    (tmp / "adir.yaml").mkdir()
    return ["pi-groups", str(tmp / "adir.yaml")], "adir.yaml"


def not_utf8(tmp: Path) -> tuple[list[str], str]:
    (tmp / "system.yaml").write_bytes(b"\xff\xfe\x00kind")
    return ["pi-groups", str(tmp / "system.yaml")], "system.yaml"


# id, builder, key regex, value regex (after "got "), expected regex (after "expected ")
CASES = [
    ("unknown_top_level_key", pi_groups_of(with_top(moon(), colour="red")), r"colour", r"'red'", r"one of the keys kind, name"),
    ("typo_m_1", pi_groups_of(renamed("m1", "m_1")), r"parameters\.m_1", r"'60 kg'", r"a parameter of a rigid_arm: m\{i\}"),
    ("typo_Jlxx", pi_groups_of(renamed("J1xx", "Jlxx")), r"parameters\.Jlxx", r"'0\.044 kg\*m\^2'", r"a parameter of a rigid_arm"),
    ("missing_J2yy", pi_groups_of(moon(J2yy=None)), r"parameters\.J2yy", r"None", r"the parameter J2yy"),
    ("zero_link_mass", pi_groups_of(moon(m1="0 kg")), r"parameters\.m1", r"'0 kg'", r"a positive value \(mass of link i\)"),
    ("negative_link_mass", pi_groups_of(moon(m2="-60 kg")), r"parameters\.m2", r"'-60 kg'", r"a positive value"),
    ("negative_joint_mass", pi_groups_of(moon(M2="-6 kg")), r"parameters\.M2", r"'-6 kg'", r"a value >= 0 \(mass of joint j"),
    ("zero_length", pi_groups_of(moon(l1="0 m")), r"parameters\.l1", r"'0 m'", r"a positive value \(length of link i"),
    ("negative_inertia", pi_groups_of(moon(J1yy="-125.02 kg*m^2")), r"parameters\.J1yy", r"'-125\.02 kg\*m\^2'", r"a positive value"),
    ("negative_rotor_inertia", pi_groups_of(moon(Ih1="-3 kg*m^2")), r"parameters\.Ih1", r"'-3 kg\*m\^2'", r"a value >= 0"),
    ("mass_in_metres", pi_groups_of(moon(m1="60 m")), r"parameters\.m1", r"'60 m'", r"a value of dimension M \(mass of link i\), not L"),
    ("unparseable_unit", pi_groups_of(moon(m1="60 kgg")), r"parameters\.m1", r"'60 kgg'", r"a number with a unit pint understands \('kgg'"),
    ("unbalanced_paren", pi_groups_of(moon(m1="60 kg)")), r"parameters\.m1", r"'60 kg\)'", r"a number with a unit pint understands"),
    ("dangling_power", pi_groups_of(moon(m1="60 kg**")), r"parameters\.m1", r"'60 kg\*\*'", r"a unit whose powers are single numbers"),
    ("infinite_value", pi_groups_of(moon(m1="1e999 kg")), r"parameters\.m1", r"'1e999 kg'", r"a finite number"),
    ("value_is_a_list", pi_groups_of(moon(m1=[60, 1])), r"parameters\.m1", r"\[60, 1\]", r"a number with a unit, e\.g\. '60 kg'"),
    ("value_is_bare_number", pi_groups_of(moon(m1=60)), r"parameters\.m1", r"60", r"a value of dimension M .*, not 1"),
    ("unknown_kind", pi_groups_of(with_top(moon(), kind="scara")), r"kind", r"'scara'", r"one of rigid_arm, flexible_link"),
    ("yaml_syntax_error", pi_groups_of("kind: rigid_arm\nparameters: [m1: 60 kg\n"), r"line \d+", r".+", r"valid YAML"),
    ("not_a_mapping", pi_groups_of("- just\n- a list\n"), r"<top level>", r"'list'", r"a mapping of keys to values"),
    ("file_missing", missing_file, r"<file>", r"'.*nope\.yaml'", r"an existing YAML file"),
    ("file_is_directory", directory, r"<file>", r"'.*adir\.yaml'", r"a readable UTF-8 YAML file"),
    ("file_not_utf8", not_utf8, r"<file>", r"'.*system\.yaml'", r"a readable UTF-8 YAML file"),
    ("unknown_options_key", pi_groups_of(with_top(moon(), options={"J2": "J1xx"})), r"options\.J2", r"'J1xx'", r"one of the keys J1"),
    ("bad_option_value", pi_groups_of(with_top(moon(), options={"J1": "J2xx"})), r"options\.J1", r"'J2xx'", r"one of J1xx, J1yy, J1zz"),
    ("index_beyond_links", pi_groups_of(moon(r3="0.04 m")), r"parameters\.r3", r"'0\.04 m'", r"an index from 1 to 2"),
    (
        "flexible_no_density",
        pi_groups_of(flex(parameters={k: v for k, v in flex()["parameters"].items() if k != "rho_v"})),
        r"parameters\.rho_v",
        r"None",
        r"exactly one of rho_v",
    ),
    (
        "base_dependent_in_file",
        pi_groups_of(with_top(moon(), base=["m1", "m2", "Omega"])),
        r"base",
        r"\['m1', 'm2', 'Omega'\]",
        r"dimensionally independent base variables \(m1: M, m2: M, Omega: T\^-1 are not\)",
    ),
    (
        "base_dependent_option",
        pi_groups_of(moon(), "--base", "m1,m2,Omega"),
        r"--base",
        r"'m1,m2,Omega'",
        r"dimensionally independent base variables",
    ),
    (
        "base_unknown_name",
        pi_groups_of(moon(), "--base", "m1,k9,Omega"),
        r"--base",
        r"'m1,k9,Omega'",
        r"a parameter or derived quantity of this system \(m1, ",
    ),
    (
        "base_misses_time",
        pi_groups_of(moon(), "--base", "m1,k1"),
        r"--base",
        r"'m1,k1'",
        r"a base that spans L T\^-2 \(the dimension of g\)",
    ),
    (
        "flexible_base_two_lengths",
        pi_groups_of(flex(base=["rho_v", "l", "d"])),
        r"base",
        r"\['rho_v', 'l', 'd'\]",
        r"dimensionally independent base variables \(rho_v: M L\^-3, l: L, d: L are not\)",
    ),
    (
        "flexible_base_misses_time",
        pi_groups_of(flex(base=["rho_v", "l"])),
        r"base",
        r"\['rho_v', 'l'\]",
        r"a base that spans M L\^-1 T\^-2 \(the dimension of E\)",
    ),
    (
        "design_fix_dependent",
        design_of(design({"m1": "1 kg", "m2": "1 kg", "g": "9.81 m/s^2"})),
        r"fix",
        r"\['g', 'm1', 'm2'\]",
        r"dimensionally independent quantities \(m1: M, m2: M, g: L T\^-2 are not\)",
    ),
    (
        "design_fix_two_only",
        design_of(design({"m1": "1 kg", "g": "9.81 m/s^2"})),
        r"fix",
        r"\['g', 'm1'\]",
        r"exactly 3 quantities of system 2",
    ),
    (
        "design_fix_not_a_parameter",
        design_of(design({"g": "9.81 m/s^2", "m1": "1 kg", "mass": "3 kg"})),
        r"fix\.mass",
        r"'3 kg'",
        r"a parameter of .*moon\.yaml: m1, m2",
    ),
    (
        "design_fix_wrong_dimension",
        design_of(design({**GOOD_FIX, "J1xx": "0.72 kg"})),
        r"fix\.J1xx",
        r"'0\.72 kg'",
        r"a value of dimension M L\^2, not M",
    ),
    ("design_fix_zero", design_of(design({**GOOD_FIX, "g": "0 m/s^2"})), r"fix\.g", r"'0 m/s\^2'", r"a positive value"),
    (
        "design_fix_not_mapping",
        design_of(design(["g", "m1", "J1xx"])),
        r"fix",
        r"\['g', 'm1', 'J1xx'\]",
        r"a mapping of system-2 quantities",
    ),
    ("design_unknown_key", design_of(design(GOOD_FIX, colour="red")), r"colour", r"'red'", r"one of the keys system, name, fix"),
    ("design_missing_name", design_of({"system": "moon.yaml", "fix": GOOD_FIX}), r"name", r"None", r"the key 'name'"),
    ("design_base_not_a_list", design_of(design(GOOD_FIX, base="m1")), r"base", r"'m1'", r"a list of parameter names"),
    (
        "design_factor_bad_unit",
        named(design_of(design(GOOD_FIX), "--factor", "N*mm*kgg"), "<argument>"),
        r"--factor",
        r"'N\*mm\*kgg'",
        r"a number with a unit pint",
    ),
    ("design_write_without_output", design_of(design(GOOD_FIX), "--write"), r"output", r"None", r"an output path in the design file"),
    ("audit_missing_controller", audit_of(no_controller()), r"controller", r"None", r"a controller section with the published gains"),
    ("audit_empty_gain_list", audit_of(empty_gain()), r"controller\.gains\.K", r"\[\]", r"a value with a unit, or a list"),
    (
        "audit_different_gains",
        named(audit_of(moon(), SYSTEMS / "flexible_link_moon_published.yaml"), "flexible_link_moon_published.yaml"),
        r"controller\.gains",
        r"\['Kd', 'Kp'\]",
        r"the same gains as .*system\.yaml",
    ),
]


@pytest.mark.parametrize(("builder", "key", "value", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_one_line_exit_2(tmp_path, capsys, builder, key, value, expected):
    """Exit status 2 and exactly one stderr line 'equiv-bench: error: FILE: KEY: got VALUE; expected WHAT', nothing on stdout."""
    argv, file_name = builder(tmp_path)
    rc = main(argv)
    captured = capsys.readouterr()
    assert rc == 2, captured
    assert captured.err.count("\n") == 1 and captured.err.endswith("\n"), captured.err
    pattern = rf"equiv-bench: error: \S*{re.escape(file_name)}: {key}: got {value}; expected {expected}"
    assert re.match(pattern, captured.err), (pattern, captured.err)
    assert "Traceback" not in captured.err
    assert captured.out == ""


def _cli() -> list[str]:
    exe = Path(sys.executable).parent / "equiv-bench"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "equiv_bench.cli"]


@pytest.mark.parametrize(
    ("case", "key"),
    [("unbalanced_paren", r"parameters\.m1"), ("design_fix_dependent", r"fix")],
)
def test_bad_input_subprocess_has_no_traceback(tmp_path, case, key):
    """The installed `equiv-bench` script exits 2 with one stderr line and no 'Traceback' (the real process, not main())."""
    builder = dict((c[0], c[1]) for c in CASES)[case]
    argv, file_name = builder(tmp_path)
    proc = subprocess.run([*_cli(), *argv], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert re.match(rf"equiv-bench: error: \S*{re.escape(file_name)}: {key}: got ", proc.stderr), proc.stderr


def test_argparse_usage_error_exits_2(capsys):
    """A missing positional argument is argparse's usage error: SystemExit(2), message on stderr, no traceback."""
    with pytest.raises(SystemExit) as info:
        main(["pi-groups"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err
