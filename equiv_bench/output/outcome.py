"""The outcome of a test against its expectation, apart from the physics verdict, as test
reports write it (pytest's passed / xfailed / xpassed / failed).

An experiment may say what it expects (``expect_equivalent: true | false | motion``). The
physics verdict (EQUIVALENT, NOT EQUIVALENT, NOT EQUIVALENT with the motion agreeing) is one
thing; whether the test met its expectation is another, and the one a reader looks for first:

================  ==================  ==================  ==============================================
expected          physics verdict     outcome             banner (colour)
================  ==================  ==================  ==============================================
equivalent        equivalent          passed              PASSED: equivalent, as expected (green)
equivalent        not equivalent      failed              FAILED: not equivalent, expected equivalent (red)
not equivalent    not equivalent      expected failure    NEGATIVE CONTROL PASSED: not equivalent, as expected (neutral)
not equivalent    equivalent          unexpected pass     UNEXPECTED PASS: equivalent, expected not equivalent (red)
motion            motion only         expected failure    PASSED AS EXPECTED: the motion agrees, the torques differ (neutral)
none              any                 no expectation      the physics verdict (neutral)
================  ==================  ==================  ==============================================

An unexpected pass is a negative control that failed to fail: the check cannot see what it is
there to see, so it is shown as a failure.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

#: The outcomes, in the order a reader triages them.
OUTCOMES = ("failed", "unexpected pass", "expected failure", "passed", "no expectation")
#: The CSS class (colour) of each outcome: red for what needs a look, green for a pass, neutral otherwise.
CSS = {"failed": "bad", "unexpected pass": "bad", "expected failure": "neutral", "passed": "ok", "no expectation": "neutral"}


@dataclass(frozen=True)
class Outcome:
    """A test's outcome against its expectation, and the physics verdict it came from."""

    outcome: str  #: one of :data:`OUTCOMES`
    head: str  #: the banner's headline
    physics: str  #: EQUIVALENT, NOT EQUIVALENT or NOT EQUIVALENT (the motion agrees)
    expected: str  #: what the experiment expects, in words
    css: str  #: ok / neutral / bad

    def to_dict(self) -> dict[str, str]:
        return asdict(self)


def physics_text(equivalent: bool, motion_equivalent: bool) -> str:
    """The physics verdict in capitals."""
    if equivalent:
        return "EQUIVALENT"
    return "NOT EQUIVALENT (the motion agrees)" if motion_equivalent else "NOT EQUIVALENT"


def outcome(equivalent: bool, motion_equivalent: bool, expect: bool | str | None) -> Outcome:
    """The outcome of a run whose verdict is ``equivalent`` (``motion_equivalent``) against ``expect_equivalent``."""
    physics = physics_text(equivalent, motion_equivalent)
    if expect is None:
        return Outcome("no expectation", physics, physics, "no expectation (expect_equivalent not set)", "neutral")
    if expect == "motion":
        words = "the motion to agree and the torques to differ (expect_equivalent: motion)"
        if motion_equivalent and not equivalent:
            return Outcome("expected failure", "PASSED AS EXPECTED: the motion agrees, the torques differ", physics, words, "neutral")
        if equivalent:
            return Outcome("unexpected pass", "UNEXPECTED PASS: equivalent, expected the torques to differ", physics, words, "bad")
        return Outcome("failed", "FAILED: the motion differs, expected it to agree", physics, words, "bad")
    if expect:
        words = "equivalent (expect_equivalent: true)"
        if equivalent:
            return Outcome("passed", "PASSED: equivalent, as expected", physics, words, "ok")
        return Outcome("failed", f"FAILED: {physics.lower()}, expected equivalent", physics, words, "bad")
    words = "not equivalent: a negative control (expect_equivalent: false)"
    if not equivalent:
        return Outcome("expected failure", "NEGATIVE CONTROL PASSED: not equivalent, as expected", physics, words, "neutral")
    return Outcome("unexpected pass", "UNEXPECTED PASS: equivalent, expected not equivalent (the negative control did not fail)", physics, words, "bad")


def of_report(report: dict[str, object]) -> Outcome:
    """The outcome of a run from its ``report.json`` data."""
    verdict = report.get("verdict") if isinstance(report.get("verdict"), dict) else {}
    return outcome(bool(report.get("equivalent")), bool(verdict.get("motion_equivalent")), report.get("expect_equivalent"))  # type: ignore[union-attr,arg-type]


@dataclass(frozen=True)
class Badge:
    """One labelled finding of a page's banner (a prediction has two: its bound, and the prototype's equivalence)."""

    head: str
    text: str
    css: str

    def to_dict(self) -> dict[str, str]:
        return asdict(self)


def prediction_badges(within_bound: bool, worst_ratio: float, equivalent: bool, motion_equivalent: bool, cause: str = "") -> list[Badge]:
    """A prediction's two findings, apart: whether the prediction error stays within its bound
    (``worst_ratio``: the largest error over bound of any channel), and whether the measured
    prototype is equivalent to the flight arm (``cause``: what differs, e.g. ``Pi_m2 +7.0%``)."""
    from equiv_bench.output.numbers import sig

    if within_bound:
        bound = Badge("BOUND HOLDS", f"margin {sig(worst_ratio, 2)}: the largest error is {sig(worst_ratio, 2)} of its bound (1 at the limit)", "ok")
    else:
        bound = Badge("BOUND EXCEEDED", f"largest error / bound {sig(worst_ratio, 3)}: the prediction is off by more than it claims", "bad")
    physics = physics_text(equivalent, motion_equivalent)
    if equivalent:
        proto = Badge("PROTOTYPE EQUIVALENT", "the measured prototype agrees with the flight arm's simulation within tolerance", "ok")
    else:
        proto = Badge(f"PROTOTYPE {physics}", cause or "the measured prototype differs from the flight arm's simulation", "neutral")
    return [bound, proto]
