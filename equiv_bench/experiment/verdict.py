"""The verdict: two systems are equivalent when every channel agrees, and why they do not.

Equivalence is a claim about everything the two systems do: the nondimensional joint angles
``q``, joint velocities ``qd`` and actuator torques (and, for the flexible link, the tip
deflection) must each agree within their tolerance, relative to the channel's scale over the
run (:mod:`equiv_bench.experiment.compare`). A model-based controller (sliding mode, the
compensation of Eq. 25) whose design model is the wrong system cancels the difference in the
motion; the torques then differ, and the verdict says so in words.

When the runs differ, the verdict names the cause: the pi groups that differ (system files),
the model fields that break the common scale (MJCF systems), or, when none does, what else
can: an unscaled physics step or sample period, or a controller whose output at equal
nondimensional states differs between the systems (:func:`probe_controller`): a dimensional
constant in its law that it does not declare, so the scaling law (Eq. 27) cannot map it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from equiv_bench.experiment.compare import Comparison
from equiv_bench.experiment.objects import channel_label, is_object_channel
from equiv_bench.experiment.outcomes import FLOOR_MARGIN, Chaos
from equiv_bench.experiment.setup import Prepared, make_controller, plant_model
from equiv_bench.experiment.sources import mismatch_causes
from equiv_bench.similitude.scaling import PiMismatch

#: The channels the verdict checks, when the runs log them, in the order reported.
VERDICT_CHANNELS: tuple[str, ...] = ("q", "qd", "torque", "deflection")
#: The channels of the motion (what ``expect_equivalent: motion`` expects to agree).
MOTION_CHANNELS: tuple[str, ...] = ("q", "qd", "deflection")
class _Labels(dict[str, str]):
    """The channels' names in words; an uncontrolled joint's or a contact force's from its key (``box position``)."""

    def __missing__(self, key: str) -> str:
        return channel_label(key)


CHANNEL_LABELS: dict[str, str] = _Labels({
    "q": "joint angles",
    "qd": "joint velocities",
    "torque": "actuator torques",
    "deflection": "tip deflection",
    "tip": "tip position",
    "command": "controller command",
})
#: Relative difference of two nondimensional quantities (steps, controller outputs) counted as rounding.
SAME_RTOL = 1e-9


def percent_or_e(x: float) -> str:
    """``1.25%`` for a relative difference of at least 1e-4, else ``3.1e-15``."""
    if not math.isfinite(x):
        return "inf"
    return f"{x:.2%}" if abs(x) >= 1e-4 else f"{x:.1e}"


@dataclass(frozen=True)
class ChannelVerdict:
    """One channel against its tolerance (relative to the channel's scale)."""

    channel: str
    absolute: float  #: largest nondimensional difference
    relative: float  #: ``absolute / scale``
    scale: float
    tolerance: float

    @property
    def passed(self) -> bool:
        return self.relative <= self.tolerance

    def to_dict(self) -> dict[str, object]:
        return {
            "channel": self.channel,
            "quantity": CHANNEL_LABELS[self.channel],
            "max_abs": self.absolute,
            "relative": self.relative,
            "scale": self.scale,
            "tolerance": self.tolerance,
            "passed": self.passed,
        }


@dataclass(frozen=True)
class Verdict:
    """Whether the systems are equivalent, channel by channel, and the explanation in words."""

    equivalent: bool
    channels: dict[str, ChannelVerdict]
    explanation: str  #: one sentence: what agrees and what does not, with the figures
    causes: tuple[str, ...] = ()  #: what differs between the systems (pi groups, fields, settings)
    chaos: Chaos | None = None  #: a scene with objects: its rounding floor; when chaotic, the outcomes' test

    @property
    def failing(self) -> list[str]:
        return [c for c, v in self.channels.items() if not v.passed]

    @property
    def motion_equivalent(self) -> bool:
        """Everything that moves agrees (joint angles and velocities, deflection, the objects' channels), whatever
        the actuator torques do."""
        return all(v.passed for c, v in self.channels.items() if c in MOTION_CHANNELS or is_object_channel(c))

    def meets(self, expected: bool | str | None) -> bool | None:
        """Whether the verdict is what ``expect_equivalent`` says (``None`` without an expectation)."""
        if expected is None:
            return None
        if expected == "motion":  # the motion agrees and it is the torques (only they) that differ
            torque = self.channels.get("torque")
            return self.motion_equivalent and not self.equivalent and torque is not None and not torque.passed
        return self.equivalent == expected

    @property
    def text(self) -> str:
        """The verdict as one line: EQUIVALENT or NOT EQUIVALENT, the explanation and the causes."""
        head = "EQUIVALENT" if self.equivalent else "NOT EQUIVALENT"
        cause = f" ({'; '.join(self.causes)})" if self.causes else ""
        return f"{head}: {self.explanation}{cause}"

    def to_dict(self) -> dict[str, object]:
        return {
            "equivalent": self.equivalent,
            "text": self.text,
            "explanation": self.explanation,
            "causes": list(self.causes),
            "failing": self.failing,
            "motion_equivalent": self.motion_equivalent,
            "channels": {c: v.to_dict() for c, v in self.channels.items()},
            "chaos": self.chaos.to_dict() if self.chaos is not None else None,
        }


def _explain(channels: dict[str, ChannelVerdict], model_based: bool, compensated: bool, command: float | None) -> str:
    if all(v.passed for v in channels.values()):
        return "every channel agrees within its tolerance: " + ", ".join(
            f"{CHANNEL_LABELS[c]} {percent_or_e(v.relative)} (tol {v.tolerance:g})" for c, v in channels.items()
        )
    motion = [v for c, v in channels.items() if c != "torque"]
    torque = channels.get("torque")
    if motion and all(v.passed for v in motion) and torque is not None and not torque.passed:  # the torques alone differ
        agree = percent_or_e(max(v.relative for v in motion))
        differ = f"the torques differ by {percent_or_e(torque.relative)} (tolerance {torque.tolerance:g})"
        if compensated:
            cmd = f" and the controller's command to {percent_or_e(command)}" if command is not None else ""
            return (
                f"the joint motion agrees to {agree}{cmd} under the compensation of Eq. 25; {differ}: "
                "the compensation effort F_x (Eq. 26) that the as-built arm's actuators must deliver"
            )
        why = " because the controller's model cancels the difference" if model_based else ""
        return f"the joint motion agrees to {agree}{why}; {differ}"
    failing = [(CHANNEL_LABELS[c], f"{percent_or_e(v.relative)} (tolerance {v.tolerance:g})") for c, v in channels.items() if not v.passed]
    passing = [f"{CHANNEL_LABELS[c]} {percent_or_e(v.relative)}" for c, v in channels.items() if v.passed]
    (label, figure), rest = failing[0], failing[1:]
    text = f"the {label} {'differ' if label.endswith('s') else 'differs'} by {figure}" + "".join(f", the {lab} by {fig}" for lab, fig in rest)
    return text + (f"; within tolerance: {', '.join(passing)}" if passing else "")


def signed(x: float) -> str:
    """``+1.25%`` for a relative difference of at least 1e-4, else ``-2.1e-06``."""
    return f"{x:+.2%}" if abs(x) >= 1e-4 else f"{x:+.1e}"


def pi_difference(m: PiMismatch) -> str:
    """``Pi_l2 -5.00%``; a group that is 0 in system 1 by its values (``Pi_cv1 0 -> 452.2``)."""
    if m.value1 == 0:
        return f"Pi_{m.name} 0 -> {m.value2:.4g}"
    return f"Pi_{m.name} {signed(m.relative)}"


def _chaotic(chaos: Chaos, channels: dict[str, ChannelVerdict]) -> str:
    """``chaotic after first contact at tau = 2.09 (...); before it ...; outcomes agree, p = 0.24 (...)``."""
    floor = chaos.floor
    name, spread = floor.largest
    touch = f"after first contact at tau = {floor.first_contact:.3g}" if floor.first_contact is not None else f"from tau = {floor.onset:.3g}"
    head = (
        f"chaotic {touch}: {floor.directions} runs of system 1 alone, its start perturbed by {floor.size:g} in random directions, "
        f"spread past the tolerance from tau = {floor.onset:.3g} (the {CHANNEL_LABELS[name]} by {percent_or_e(spread)})"
    )
    failing = [f"the {CHANNEL_LABELS[c]} by {percent_or_e(v.relative)} (tolerance {v.tolerance:g})" for c, v in channels.items() if not v.passed]
    worst = max(channels.values(), key=lambda v: v.relative / v.tolerance)
    before = (f"before tau = {floor.window_end:.3g}, where rounding is still {FLOOR_MARGIN:g} times below the tolerance, "
              + (f"the channels differ: {', '.join(failing)}" if failing else f"every channel agrees (largest: {CHANNEL_LABELS[worst.channel]} {percent_or_e(worst.relative)})"))  # fmt: skip
    test = chaos.test.summary() if chaos.test is not None else "no outcome ensemble"
    return f"{head}; {before}; {test}"


def decide(prepared: Prepared, comparison: Comparison, differing: list[PiMismatch], chaos: Chaos | None = None) -> Verdict:
    """Every verdict channel against its tolerance; the causes when they do not all agree. With a chaotic
    scene (``chaos``, :mod:`~equiv_bench.experiment.outcomes`): ``comparison`` is of the window before the
    rounding floor nears the tolerance, and the outcomes must agree too."""
    exp = prepared.experiment
    tolerances = exp.channel_tolerances()
    channels = {
        c: ChannelVerdict(c, e.max_abs, e.relative, e.scale, tolerances[c])
        for c in VERDICT_CHANNELS
        if (e := comparison.errors.get(c)) is not None
    }
    channels |= {c: ChannelVerdict(c, e.max_abs, e.relative, e.scale, tolerances["objects"]) for c, e in comparison.errors.items() if is_object_channel(c)}
    equivalent = all(v.passed for v in channels.values())
    chaotic = chaos is not None and chaos.floor.chaotic
    if chaotic:
        equivalent = equivalent and chaos.test is not None and chaos.test.agree  # type: ignore[union-attr]
    model_based = prepared.controller_cls.NEEDS_MODEL or exp.controller.compensation
    compensated = any(s.compensate for s in prepared.sides.values())
    command = comparison.errors["command"].relative if "command" in comparison.errors else None
    explanation = _chaotic(chaos, channels) if chaotic else _explain(channels, model_based, compensated, command)  # type: ignore[arg-type]
    if chaos is not None and not chaotic:
        name, spread = chaos.floor.largest
        explanation += (f"; not chaotic: {chaos.floor.directions} runs of system 1 alone, its start perturbed by {chaos.floor.size:g}, "
                        f"stay within {percent_or_e(spread)} ({CHANNEL_LABELS[name]})")  # fmt: skip
    causes: list[str] = [pi_difference(m) for m in differing]
    causes += mismatch_causes(prepared.mismatches)
    if not equivalent and not causes:
        causes = diagnose(prepared)
    return Verdict(equivalent, channels, explanation, tuple(causes), chaos)


# ------------------------------------------------------------------ diagnosis
def _relative(a: float, b: float) -> float:
    return abs(a - b) / max(abs(a), abs(b)) if max(abs(a), abs(b)) > 0 else 0.0


def diagnose(prepared: Prepared) -> list[str]:
    """What else differs when no pi group and no model field does (checked, not guessed)."""
    s1, s2 = prepared.sides["system1"], prepared.sides["system2"]
    found = []
    step1, step2 = s1.Omega * s1.timestep, s2.Omega * s2.timestep
    if _relative(step1, step2) > SAME_RTOL:
        found.append(f"the physics step is not scaled: Omega h = {step1:.6g} on system 1, {step2:.6g} on system 2")
    period1, period2 = step1 * s1.sample_steps, step2 * s2.sample_steps
    if s1.sample_steps != s2.sample_steps and _relative(period1, period2) > SAME_RTOL:
        found.append(f"the sample period is not scaled: Omega T = {period1:.6g} on system 1, {period2:.6g} on system 2")
    if s1.integrator != s2.integrator:
        found.append(f"the integrators differ: {s1.integrator} vs {s2.integrator}")
    if found:
        return found
    mismatch = probe_controller(prepared)
    if mismatch > SAME_RTOL:
        kind = prepared.experiment.controller.kind
        declared = ", ".join(prepared.controller_cls.dimensions()) or "none"
        return [
            f"controller {kind} does not scale by Eq. 27: at equal nondimensional states its nondimensional output differs "
            f"by {percent_or_e(mismatch)} between the systems, so its law holds a dimensional parameter it does not declare "
            f"(declared: {declared})"
        ]
    return [
        "no pi group, model field, step, sample period or controller output differs: the difference arises in the "
        "simulation itself (contacts or a constraint solver with a dimensional stopping rule, or chaotic dynamics)" + _solver(prepared)
    ]


def _solver(prepared: Prepared) -> str:
    """The solver settings both models ran with, when a constraint can arise (``simulation.solver_*`` set them)."""
    from equiv_bench.control.batch import constraint_free

    models = [plant_model(s) for s in prepared.sides.values()]
    if all(constraint_free(m) for m in models):
        return ""
    shown = "; ".join(f"{label}: tolerance {m.opt.tolerance:g}, at most {m.opt.iterations} iterations" for label, m in zip(prepared.sides, models, strict=True))
    return f"; MuJoCo's solver ran with {shown} (simulation.solver_tolerance: 0 runs every iteration)"


def probe_controller(prepared: Prepared, samples: int = 16, seed: int = 0) -> float:
    """Largest difference of the two systems' nondimensional controller outputs at equal nondimensional
    states, relative to their peak (0 for a law that the scaling law maps exactly).

    Fresh controllers of both sides are called in the same sequence, at the same ``tau``, joint
    angles and ``qd / Omega`` (drawn around the reference, seeded), with each side's own sample
    period, so a stateful law (an integrator) sees equal nondimensional histories.
    """
    sides = [prepared.sides["system1"], prepared.sides["system2"]]
    controllers = [make_controller(prepared, s) for s in sides]
    ref = prepared.reference
    n = sides[0].n_joints
    rng = np.random.default_rng(seed)
    position = prepared.controller_cls.OUTPUT == "position"
    span = max(ref.goal.max() - ref.start.min(), ref.start.max() - ref.goal.min(), 1.0)
    tau_end = sides[0].duration * sides[0].Omega
    worst = peak = 0.0
    for k in range(samples):
        tau = tau_end * k / samples
        q = ref.start + (ref.goal - ref.start) * rng.uniform(0.0, 1.0, n) + 0.1 * span * rng.standard_normal(n)
        qd_hat = 0.5 * rng.standard_normal(n)
        outs = []
        for side, law in zip(sides, controllers, strict=True):
            t = tau / side.Omega
            u = law(t, q.copy(), qd_hat * side.Omega, ref.target(t, side.Omega), side.timestep * side.sample_steps)
            outs.append(np.asarray(u, dtype=float) / (1.0 if position else side.refs.torque))
        worst = max(worst, float(np.max(np.abs(outs[0] - outs[1]))))
        peak = max(peak, float(np.max(np.abs(outs[0]))))
    return worst / peak if peak > 0 else worst
