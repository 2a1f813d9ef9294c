"""The words and numbers of the pages (issue 26), without a browser: the outcome table, the number
formats, the reason beside a verdict and the offline fix of mujoco.sysid's report."""

from __future__ import annotations

import pytest

from equiv_bench.output.numbers import margin, percent, readable_quantity, si, sig, with_interval
from equiv_bench.output.outcome import outcome, prediction_badges
from equiv_bench.output.reason import reason_lines
from equiv_bench.output.strip import roles
from equiv_bench.output.sysid_page import DESIGNED_AT_ZERO, offline_report


def test_outcome_table() -> None:
    """Every row of the table in equiv_bench/output/outcome.py; what needs a look is red, a negative control that failed as it must is not."""
    rows = {
        (True, True, True): ("passed", "ok"),
        (False, False, True): ("failed", "bad"),
        (False, True, True): ("failed", "bad"),
        (False, False, False): ("expected failure", "neutral"),
        (True, True, False): ("unexpected pass", "bad"),
        (False, True, "motion"): ("expected failure", "neutral"),
        (False, False, "motion"): ("failed", "bad"),
        (True, True, "motion"): ("unexpected pass", "bad"),
        (True, True, None): ("no expectation", "neutral"),
    }
    for args, (name, css) in rows.items():
        o = outcome(*args)
        assert (o.outcome, o.css) == (name, css), (args, o)
    assert outcome(False, False, False).head == "NEGATIVE CONTROL PASSED: not equivalent, as expected"


def test_prediction_badges_keep_bound_and_equivalence_apart() -> None:
    bound, proto = prediction_badges(True, 0.97, False, False, "Pi_m2 +7.01%")
    assert (bound.head, bound.css) == ("BOUND HOLDS", "ok") and "margin 0.97" in bound.text
    assert (proto.head, proto.css) == ("PROTOTYPE NOT EQUIVALENT", "neutral") and proto.text == "Pi_m2 +7.01%"
    bound, proto = prediction_badges(False, 1.3, True, True)
    assert (bound.head, bound.css) == ("BOUND EXCEEDED", "bad") and proto.head == "PROTOTYPE EQUIVALENT"


@pytest.mark.parametrize(
    ("value", "text"),
    [(sig(0.015), "0.01500"), (sig(369.27), "369.3"), (sig(1e-16), "1.000e-16"), (si(0.1397, "kg"), "139.7 g"), (si(69e9, "Pa"), "69.00 GPa"),
     (si(2.5e-3, "N*m"), "2.500 mN*m"), (si(1500.0, "kg"), "1500 kg"), (percent(0.1), "+10.0%"), (percent(3e-15), "+3.0e-15"),
     (margin(0.015, 0.01), "×1.50"), (margin(0.0042, 0.01), "×0.420"), (with_interval(1.27, 0.000236), "1.27000 ± 0.00024"),
     (with_interval(0.0123456, 0.0000123), "0.012346 ± 0.000012"), (readable_quantity("12100000000.0 kg*m^-1*s^-2"), "12.10 GPa"),
     (readable_quantity("69 GPa"), "69 GPa"), (readable_quantity("0.20457818181818188 kg*m^2"), "0.2046 kg*m^2"),
     (readable_quantity("1.5 kg*m^2*s^-2"), "1.500 N*m")],
)  # fmt: skip
def test_numbers_as_engineers_write_them(value: str, text: str) -> None:
    assert value == text


def test_the_reason_names_the_parameter_and_what_the_design_needs() -> None:
    report = {
        "settings": {"system2": {"errors": {"M2": 0.1}, "set": {}}, "system1": {}},
        "pi_groups": {"system1": [{"name": "Pi_M2", "parameter": "M2"}]},
        "differing_groups": [{"group": "Pi_M2", "system1": 0.1, "system2": 0.11, "relative_difference": 0.1}],
        "systems": {"system1": {"name": "moon_arm", "parameters_as_written": {"M2": "6 kg"}},
                    "system2": {"name": "earth_arm_as_built", "parameters_as_written": {"M2": "0.13970000000000002 kg"}}},
    }  # fmt: skip
    assert reason_lines(report) == ["Pi_M2 0.100 -> 0.110 (+10%): M2 of earth_arm_as_built is 139.7 g (+10% as built), the design needs 127.0 g"]
    # Its negative control: nothing differs, no reason beyond the verdict's own causes (none).
    assert reason_lines(report | {"differing_groups": [], "verdict": {"causes": []}}) == []


def test_roles_follow_gravity_not_labels() -> None:
    assert roles({"system1": 1.64, "system2": 9.81}) == {"system1": "flight", "system2": "prototype"}
    assert roles({"system1": 9.81, "system2": 1.62}) == {"system1": "prototype", "system2": "flight"}
    assert roles({"system1": 9.81, "system2": 9.81}) == {"system1": "flight", "system2": "prototype"}


def test_sysid_report_offline_and_no_relative_change_from_zero() -> None:
    html = (
        "<style>@import url('https://fonts.googleapis.com/css2?family=DM+Sans&display=swap');\nbody{}</style>"
        '<tr><td class="pt_param">cv1</td><td class="pt_nominal" style="color: x;">0.0054</td><td class="pt_nominal">0.0000</td>'
        '<td class="pt_large_error">0.1508</td><td class="pt_large_error">1508122919.9%</td></tr>'
        '<tr><td class="pt_param">m2</td><td class="pt_nominal">1.2700</td><td class="pt_medium_error">7.0%</td></tr>'
    )
    out = offline_report(html)
    assert "googleapis" not in out and "body{}" in out
    assert "1508122919.9%" not in out and DESIGNED_AT_ZERO in out and "0.1508" in out
    assert "7.0%" in out  # a parameter designed at a value keeps its relative change
