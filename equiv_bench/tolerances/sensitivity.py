"""Sensitivity of the nondimensional trajectory to every pi group (Sec. IV.A, Eq. 12-17).

For one system of an experiment (default system 2), every parameter ``p_j`` of its as-built
plant is changed by a relative step ``+delta`` and ``-delta`` (``SystemRef.errors``, applied by
:func:`equiv_bench.experiment.runner.load_side` to the plant only: the controller keeps its gains and
its nominal design model) and the closed loop is run on the nominal step and tau grid.
With the base variables held fixed, ``Pi_j = p_j / prod_k b_k^e_k`` changes by the same
relative amount as ``p_j``, and

    X_j(tau) = d q_hat / d Pi_j ~ (q_hat(+) - q_hat(-)) / (Pi_j(+) - Pi_j(-))     (per joint)

(central differences, with the realised parameter values). ``Pi_j X_j`` is the change of
``q_hat`` per unit relative change of ``Pi_j``; its maximum over tau and joints,
``S_j = max |X_j| |Pi_j|`` (rad per 100% change), ranks the groups, and a budget of ``b`` rad
of joint error allows ``p_j`` a relative tolerance ``b / S_j`` on its own (``b / (K S_j)`` each
when all ``K`` sensitive parameters may be off at once, worst case, to first order).

Step rule: ``delta = 1e-3``; divided by 10 (down to 1e-6) while a ``+-delta`` plant is not
physical (e.g. a thin link's ``J_yy`` may move by only ``J_xx``); then divided by 10, at most
twice, while the forward and backward one-sided estimates differ by more than 10% of the
central one (curvature too large for the step). Runs whose ``q_hat`` change is below 1e-10 rad
are taken as insensitive (no refinement): visual-only groups (``r1``, ``r2``) and inertias about
axes the planar arm never turns about (``J_xx``, ``J_zz``) give ``X = 0`` exactly.

Every run (the unperturbed plant and each ``+-delta`` plant; then the refined pairs, if any) goes
to the executor at once (:func:`equiv_bench.tolerances.runs.run_plants`): with the local executor
and a batched law, all of them are one ``mujoco.batch``. The global counterpart over the file's
tolerance ranges is :mod:`equiv_bench.tolerances.sobol` (``--sobol N``).

Not analysed: derived quantities (``k1``, ``rho``, ``m``: not parameters), ``Omega`` (the time
scale of the nondimensionalisation, not a property of the plant) and parameters whose value is 0
(``Pi = 0``: no relative step, no relative tolerance). Parameters that set a base variable
(``m1``, and ``J1xx`` through ``k1 = sqrt(J1/m1)``) are analysed as *base* parameters: the same
``d q_hat / d ln p`` on the nominal references, but a change of one is a change of every group
that contains it, not of one pi group; they are listed, and ranked, apart from the groups.

An MJCF arm's fields (:func:`_model_candidates`): the toleranced addresses and the model's catalogue
(:func:`equiv_bench.mjcf.fields.sensitivity_fields`), or the ``parameters`` given. A field of dimension
``M^a L^b T^c`` is the pi group ``field / (M^a L^b T^c)`` against the experiment's reference mass,
length and time (:func:`equiv_bench.mjcf.check.reference_base`: the nominal model's total mass,
``stat.extent`` and time), which a plant's change does not move, so every field is a group. Its
step is a relative change of the value (a whole vector's magnitude), made smaller while the
plant would leave the field's physical limits.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError
from equiv_bench.experiment.compare import References
from equiv_bench.experiment.files import Experiment
from equiv_bench.experiment.runner import LABELS, Prepared, load_side, prepare
from equiv_bench.mjcf.fields import limit_violation, parse_address, sensitivity_fields
from equiv_bench.progress import progress_bar
from equiv_bench.similitude.pi_groups import pi_groups, system_base
from equiv_bench.similitude.system import System
from equiv_bench.similitude.units import Dimension, format_si
from equiv_bench.tolerances.draws import model_fields, unit_of
from equiv_bench.tolerances.executors import open_executor
from equiv_bench.tolerances.metric import budget_of
from equiv_bench.tolerances.runs import Plant, RunContext, own_plant, run_path, run_plants

STEP = 1e-3  #: first relative step
MIN_PHYSICAL_STEP = 1e-6  #: smallest step tried when larger ones give a non-physical plant
REFINEMENTS = 2  #: at most this many divisions by 10 when the one-sided estimates disagree
DISAGREEMENT = 0.1  #: ... by more than this fraction of the central estimate
NOISE = 1e-10  #: rad: a q_hat change below this is rounding, the parameter insensitive
TOP_PLOTTED = 6


@dataclass
class ParameterSensitivity:
    """The sensitivity of q_hat to one parameter (its pi group, or a base parameter)."""

    parameter: str
    kind: str  #: "pi_group" or "base"
    form: str  #: the group's written form, e.g. ``M2 / m1``; for a base parameter, what it sets
    pi: float | None  #: Pi_j (None for a base parameter)
    value: float  #: p_j, SI
    unit: str
    step: float  #: the relative step used
    refinements: int  #: divisions by 10 for curvature
    disagreement: float  #: max|forward - backward| / max|central| at the step used
    normalised: np.ndarray  #: (N, n) Pi_j X_j = d q_hat / d ln p_j, rad per unit relative change
    X: np.ndarray | None  #: (N, n) d q_hat / d Pi_j (None for a base parameter)

    @property
    def S(self) -> float:
        """``max_tau |X_j| |Pi_j|``: rad of joint error per 100% change of the parameter."""
        return float(np.max(np.abs(self.normalised)))

    @property
    def per_joint(self) -> list[float]:
        return [float(x) for x in np.max(np.abs(self.normalised), axis=0)]

    @property
    def sensitive(self) -> bool:
        return self.S * self.step > NOISE

    def allowed(self, budget: float) -> float:
        """Relative tolerance on ``p_j`` alone for ``budget`` rad (first order); inf if insensitive."""
        return budget / self.S if self.sensitive else math.inf


@dataclass
class SensitivityResult:
    experiment: Experiment
    label: str
    tau: np.ndarray
    q: np.ndarray  #: (N, n) the unperturbed q_hat
    rows: list[ParameterSensitivity]  #: ranked: pi groups first by S, then base parameters by S
    skipped: list[dict[str, str]]
    budget: float
    executor: str
    path: str
    runs: int
    wall_seconds: float
    created: str = field(default_factory=lambda: time.strftime("%Y-%m-%dT%H:%M:%S%z"))

    @property
    def groups(self) -> list[ParameterSensitivity]:
        return [r for r in self.rows if r.kind == "pi_group"]

    def row(self, parameter: str) -> ParameterSensitivity:
        return next(r for r in self.rows if r.parameter == parameter)

    def predict(self, changes: dict[str, float]) -> np.ndarray:
        """First-order change of q_hat for relative changes ``{parameter: dPi_j / Pi_j}``: ``sum_j X_j dPi_j``."""
        return sum((self.row(p).normalised * e for p, e in changes.items()), np.zeros_like(self.q))

    def table(self) -> list[dict[str, Any]]:
        sensitive = sum(1 for r in self.rows if r.sensitive)
        out = []
        rank = {"pi_group": 0, "base": 0}
        for r in self.rows:
            rank[r.kind] += 1
            rel = r.allowed(self.budget)
            share = rel / sensitive if math.isfinite(rel) else math.inf
            out.append(
                {
                    "rank": rank[r.kind],
                    "parameter": r.parameter,
                    "kind": r.kind,
                    "group": r.form,
                    "Pi": r.pi,
                    "value": r.value,
                    "unit": r.unit,
                    "S_rad_per_100pct": r.S,
                    **{f"S_joint{j + 1}": v for j, v in enumerate(r.per_joint)},
                    "allowed_relative": rel,
                    "allowed_absolute": rel * abs(r.value),
                    "allowed_relative_equal_share": share,
                    "step": r.step,
                    "refinements": r.refinements,
                    "disagreement": r.disagreement,
                }
            )
        return out

    def to_dict(self) -> dict[str, Any]:
        from equiv_bench.output.report import package_versions

        def clean(v: Any) -> Any:
            return None if isinstance(v, float) and not math.isfinite(v) else v

        return {
            "experiment": self.experiment.name,
            "source": self.experiment.source,
            "system": self.label,
            "budget_rad": self.budget,
            "definition": {
                "X": "d q_hat / d Pi_j (central difference, base variables fixed), per joint, on the nominal tau grid",
                "S": "max over tau and joints of |X_j| |Pi_j|: rad of joint error per 100% change of Pi_j (= of p_j)",
                "allowed_relative": "budget / S: relative tolerance on p_j alone (first order)",
                "allowed_relative_equal_share": "budget / (K S): each of the K sensitive parameters, all off at once (worst case)",
            },
            "step_rule": {
                "first_step": STEP,
                "physical": f"divide by 10 while a +-step plant is not physical, down to {MIN_PHYSICAL_STEP:g}",
                "refine": f"divide by 10, at most {REFINEMENTS} times, while max|forward - backward| > {DISAGREEMENT:g} max|central|",
                "noise_rad": NOISE,
            },
            "ranking": [{k: clean(v) for k, v in row.items()} for row in self.table()],
            "skipped": self.skipped,
            "path": self.path,
            "executor": self.executor,
            "runs": self.runs,
            "wall_seconds": self.wall_seconds,
            "versions": package_versions(),
            "created": self.created,
        }


# ------------------------------------------------------------------ the analysis
def _perturbed(exp: Experiment, label: str, plant: System, name: str, delta: float) -> System:
    """The plant with ``name`` times ``(1 + delta)``, through the experiment's SystemRef and load_side."""
    ref = getattr(exp, label)
    errors, sets = dict(ref.errors), dict(ref.set)
    if name in sets:
        q = plant.parameters[name]
        sets[name] = format_si(q.value * (1 + delta), q.dimension)
    else:
        errors[name] = (1 + errors.get(name, 0.0)) * (1 + delta) - 1 if name in errors else delta
    return load_side(ref.model_copy(update={"errors": errors, "set": sets}), exp, label)[1]


def _pair(exp: Experiment, label: str, plant: System, name: str, step: float) -> tuple[float, System, System] | str:
    """``(delta, plus, minus)`` with the largest physical step <= ``step``, or why there is none."""
    return _largest_step(lambda d: (_perturbed(exp, label, plant, name, d), _perturbed(exp, label, plant, name, -d)), step)


def _largest_step(make: Callable[[float], tuple[Any, Any]], step: float) -> tuple[float, Any, Any] | str:
    """``(delta, plus, minus)`` from ``make(delta)`` with the largest delta <= ``step`` that gives physical plants
    (``make`` raises :class:`InputError` for one that is not), or why there is none."""
    delta, last = step, ""
    while delta >= MIN_PHYSICAL_STEP * (1 - 1e-9):
        try:
            return (delta, *make(delta))
        except InputError as exc:
            last = exc.expected
            delta /= 10
    return f"no physical step down to {MIN_PHYSICAL_STEP:g} ({last})"


@dataclass
class _Candidates:
    """What the analysis perturbs: the unperturbed plant, each parameter's step pair, its group."""

    plant: Plant
    pairs: dict[str, tuple[float, Plant, Plant]]  #: name -> (delta, plus, minus), in order
    kinds: dict[str, str]  #: name -> ``pi_group`` or ``base``
    forms: dict[str, str]  #: name -> the group's written form, or what a base parameter sets
    pis: dict[str, float | None]  #: name -> Pi_j (None for a base parameter)
    units: dict[str, str]
    skipped: list[dict[str, str]]
    value: Callable[[Plant, str], float]  #: p_j of a plant
    pair: Callable[[str, float], tuple[float, Plant, Plant] | str]  #: a new pair at a smaller step
    fields: tuple[str, ...] = ()  #: MJCF fields perturbed (they choose the run path)


def _system_candidates(exp: Experiment, label: str, plant: System, parameters: list[str] | None, step: float) -> _Candidates:
    """Every parameter of a system file's plant (its pi group, or a base parameter)."""
    base = system_base(plant)
    groups = {g.name: g for g in pi_groups(plant)}
    derived = [n for n in plant.quantities() if n not in plant.parameters]
    c = _Candidates(plant, {}, {}, {}, {}, {}, [{"parameter": n, "reason": "derived quantity (not a parameter)"} for n in derived],
                    lambda p, n: p.value(n), lambda n, st: _pair(exp, label, plant, n, st))  # type: ignore[union-attr]  # fmt: skip
    for name, q in plant.parameters.items():
        if parameters is not None and name not in parameters:
            continue
        if name == "Omega":
            c.skipped.append({"parameter": name, "reason": "Omega: the time scale of the nondimensionalisation, not a property of the plant"})
            continue
        if q.value == 0:
            c.skipped.append({"parameter": name, "reason": "value 0: Pi = 0, no relative step or tolerance (give it a nonzero value)"})
            continue
        pair = _pair(exp, label, plant, name, step)
        if isinstance(pair, str):
            c.skipped.append({"parameter": name, "reason": pair})
            continue
        moved = [b for b, v0, v1 in zip(base.names, base.values, system_base(pair[1]).values, strict=True) if v1 != v0]
        g = groups.get(name)
        c.pairs[name] = pair
        c.kinds[name] = "base" if moved else "pi_group"
        if moved or g is None:
            c.forms[name], c.pis[name] = (f"base variable {name}" if name in base.names else f"sets base variable {', '.join(moved)}"), None
        else:
            c.forms[name], c.pis[name] = g.form, g.value
        c.units[name] = format_si(1.0, q.dimension).partition(" ")[2]
    return c


def reference_group(dimension: Dimension | None, refs: References) -> tuple[str, float]:
    """``(form, divisor)`` of a field's pi group against the side's reference mass ``M``, length ``L``
    and time ``T`` (:func:`equiv_bench.mjcf.check.reference_base`): a field of dimension
    ``M^a L^b T^c`` divided by ``M^a L^b T^c``; ``('', 1)`` for a dimensionless field (it is its own group)."""
    if dimension is None or dimension.dimensionless:
        return "", 1.0
    T = 1.0 / refs.Omega
    M = refs.torque * T**2 / refs.length**2
    a, b, c = dimension.exponents[:3]
    text = str(Dimension.of(M=a, L=b, T=c))
    return (text if " " not in text else f"({text})"), M ** float(a) * refs.length ** float(b) * T ** float(c)


def _model_candidates(exp: Experiment, prepared: Prepared, label: str, parameters: list[str] | None, step: float) -> _Candidates:
    """The fields of an MJCF side's plant: ``parameters`` (addresses), or the toleranced fields and the
    model's catalogue (:func:`equiv_bench.mjcf.fields.sensitivity_fields`). Each is a pi group against the
    reference base, which stays the nominal model's."""
    from equiv_bench.experiment.arms import model_variant

    side = prepared.sides[label]
    assert side.model is not None and side.model.spec is not None
    if parameters is not None:
        names = list(parameters)
    else:
        written = list(exp.tolerances.parameters) if exp.tolerances is not None and exp.tolerances.system == label else []
        names = list(dict.fromkeys(written + [a.text for a in sensitivity_fields(side.model.spec, side.joints.names)]))
        covered = {parse_address(n).whole for n in written}
        names = [n for n in names if n in written or parse_address(n).whole not in covered]  # one address per number
    fields = model_fields(exp, side, names, section="sensitivity" if parameters is None else "tolerances.parameters")
    by_name = {f.name: f for f in fields}

    def value(plant: Plant, name: str) -> float:
        drawn = dict(getattr(plant, "values", ()))
        return drawn.get(name, by_name[name].nominal)

    def pair(name: str, st: float) -> tuple[float, Plant, Plant] | str:
        f = by_name[name]

        def make(d: float) -> tuple[Plant, Plant]:
            out = []
            for sign in (1, -1):
                new = f.nominal * (1 + sign * d)
                why = limit_violation(f.address.whole, f.whole, f.whole_with(new))
                if why is not None:
                    raise InputError(exp.source, f.key, new, f"a physical value ({why})")
                out.append(model_variant(side.model, [(f.address, f.changed(new))], f"{side.name}_{f.name}", ((name, new),)))  # type: ignore[arg-type]
            return out[0], out[1]

        return _largest_step(make, st)

    c = _Candidates(own_plant(side), {}, {}, {}, {}, {}, [], value, pair, tuple(names))
    refs = side.refs
    for f in fields:
        if f.nominal == 0:
            c.skipped.append({"parameter": f.name, "reason": "value 0: Pi = 0, no relative step or tolerance"})
            continue
        pr = pair(f.name, step)
        if isinstance(pr, str):
            c.skipped.append({"parameter": f.name, "reason": pr})
            continue
        base, divisor = reference_group(f.dimension, refs)
        label_ = f.address.label if np.count_nonzero(f.values) <= 1 else f"|{f.address.label}|"
        c.pairs[f.name], c.kinds[f.name] = pr, "pi_group"
        c.forms[f.name] = f"{label_} / {base}" if base else label_
        c.pis[f.name] = f.nominal / divisor
        c.units[f.name] = unit_of(f.dimension) if f.dimension is not None else ""
    return c


def sensitivity(
    exp: Experiment,
    *,
    system: str = "system2",
    budget: float | None = None,
    executor: str | Any = "local",
    scheduler: str | None = None,
    step: float = STEP,
    progress: bool = True,
    parameters: list[str] | None = None,
) -> SensitivityResult:
    """Sensitivities of ``q_hat`` to every pi group of ``system``'s as-built plant, ranked.

    ``parameters``: analyse only these (default: every parameter of the plant; for an MJCF arm,
    the toleranced fields and the model's catalogue of fields, :func:`equiv_bench.mjcf.fields.sensitivity_fields`).
    """
    if system not in LABELS:
        raise InputError("<argument>", "--system", system, "system1 or system2")
    if budget is not None and not budget > 0:
        raise InputError("<argument>", "--budget", budget, "a positive joint-angle error budget in rad")
    prepared = prepare(exp)
    side = prepared.sides[system]
    if side.plant is not None:
        c = _system_candidates(exp, system, side.plant, parameters, step)
    else:
        c = _model_candidates(exp, prepared, system, parameters, step)
    candidates = list(c.pairs)

    path = run_path(prepared, system, c.fields)
    context = RunContext(prepared, system, path)
    runs = 0
    start = time.perf_counter()
    with (
        open_executor(executor, threaded=context.threaded, scheduler=scheduler) as plan,
        progress_bar(1 + 2 * len(candidates), f"sensitivity {exp.name}", progress) as bar,
    ):
        plants = [c.plant] + [p for n in candidates for p in c.pairs[n][1:]]
        first = run_plants(context, plants, plan, progress=bar.update)
        outputs = [o.q for o in first]
        runs += len(plants)
        q0, tau = outputs[0], first[0].tau
        state = {n: (*c.pairs[n], outputs[1 + 2 * i], outputs[2 + 2 * i], 0) for i, n in enumerate(candidates)}
        for _ in range(REFINEMENTS):
            refine = [n for n, s in state.items() if _disagreement(c, n, q0, *s[1:5]) > DISAGREEMENT and _moved(s[3], s[4])]
            if not refine:
                break
            pairs = {n: c.pair(n, state[n][0] / 10) for n in refine}
            refine = [n for n in refine if not isinstance(pairs[n], str)]
            new_plants = [p for n in refine for p in pairs[n][1:]]  # type: ignore[index]
            bar.total += len(new_plants)
            outs = [o.q for o in run_plants(context, new_plants, plan, progress=bar.update)]
            runs += len(new_plants)
            for i, n in enumerate(refine):
                delta, plus, minus = pairs[n]  # type: ignore[misc]
                state[n] = (delta, plus, minus, outs[2 * i], outs[2 * i + 1], state[n][5] + 1)
        name_of_plan = plan.name
    wall = time.perf_counter() - start

    rows = []
    for name in candidates:
        delta, plus, minus, qp, qm, refinements = state[name]
        p0, pp, pm = c.value(c.plant, name), c.value(plus, name), c.value(minus, name)
        normalised = (qp - qm) * (p0 / (pp - pm))
        pi = c.pis[name]
        rows.append(
            ParameterSensitivity(
                parameter=name,
                kind=c.kinds[name],
                form=c.forms[name],
                pi=pi,
                value=p0,
                unit=c.units[name],
                step=delta,
                refinements=refinements,
                disagreement=_disagreement(c, name, q0, plus, minus, qp, qm) if _moved(qp, qm) else 0.0,
                normalised=normalised,
                X=normalised / pi if pi is not None else None,
            )
        )
    rows.sort(key=lambda r: (r.kind != "pi_group", -r.S))
    return SensitivityResult(
        experiment=exp,
        label=system,
        tau=tau,
        q=q0,
        rows=rows,
        skipped=c.skipped,
        budget=budget if budget is not None else budget_of(exp, {"q": q0}),
        executor=name_of_plan,
        path=path,
        runs=runs,
        wall_seconds=wall,
    )


def _moved(qp: np.ndarray, qm: np.ndarray) -> bool:
    return float(np.max(np.abs(qp - qm))) > 2 * NOISE


def _disagreement(c: _Candidates, name: str, q0: np.ndarray, plus: Plant, minus: Plant, qp: np.ndarray, qm: np.ndarray) -> float:
    """``max|forward - backward| / max|central|`` of the one-sided estimates of d q_hat / d ln p."""
    p0, pp, pm = c.value(c.plant, name), c.value(plus, name), c.value(minus, name)
    forward = (qp - q0) * (p0 / (pp - p0))
    backward = (q0 - qm) * (p0 / (p0 - pm))
    central = (qp - qm) * (p0 / (pp - pm))
    scale = float(np.max(np.abs(central)))
    return float(np.max(np.abs(forward - backward))) / scale if scale > 0 else 0.0


# ------------------------------------------------------------------ writing
def write_csv(result: SensitivityResult, path: Path) -> Path:
    rows = result.table()
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["parameter"])
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return path


def write_plots(result: SensitivityResult, folder: Path) -> list[Path]:
    """One PNG per joint: ``Pi_j X_j(tau)`` of the most sensitive groups; and the ranking as bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    top = [r for r in result.groups if r.sensitive][:TOP_PLOTTED]
    n = result.q.shape[1]
    for j in range(n):
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for r in top:
            ax.plot(result.tau, r.normalised[:, j], label=f"Pi_{r.parameter} = {r.form}")
        ax.set_xlabel(r"nondimensional time $\tau = \Omega t$")
        ax.set_ylabel(rf"$\Pi_j\,X_j = \partial \hat q_{j + 1} / \partial \ln \Pi_j$ (rad)")
        ax.set_title(f"{result.experiment.name}, {result.label}: sensitivity of joint {j + 1}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = folder / f"sensitivity_joint{j + 1}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    ranked = [r for r in result.rows if r.sensitive]
    if ranked:
        fig, ax = plt.subplots(figsize=(8, 0.35 * len(ranked) + 1.5))
        names = [f"{r.parameter}{' (base)' if r.kind == 'base' else ''}" for r in ranked][::-1]
        ax.barh(names, [r.S for r in ranked][::-1], color=["#c44e52" if r.kind == "base" else "#4c72b0" for r in ranked][::-1])
        ax.axvline(
            result.budget, color="k", lw=1, ls="--", label=f"budget {result.budget:g} rad (S below it: even a 100% change stays within)"
        )
        ax.set_xscale("log")
        ax.set_xlabel(r"$S_j = \max_\tau |X_j|\,|\Pi_j|$ (rad per 100% change)")
        ax.set_title(f"{result.experiment.name}, {result.label}: ranking")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, axis="x", which="both")
        fig.tight_layout()
        path = folder / "sensitivity_ranking.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def write_sensitivity(result: SensitivityResult, results_root: Path, sobol: Any = None) -> Path:
    """``results/<experiment>/sensitivity-<run-id>/``: json, ranked csv, npz of X, plots (written whole, then renamed);
    with ``sobol`` (a :class:`~equiv_bench.tolerances.sobol.SobolResult`) its indices too."""
    from equiv_bench.files import json_text, staged_run_dir

    with staged_run_dir(results_root, result.experiment.name, prefix="sensitivity-") as (tmp, final):
        data = result.to_dict()
        if sobol is not None:
            from equiv_bench.tolerances.sobol import write_sobol

            data["sobol"] = sobol.to_dict()
            write_sobol(sobol, tmp)
        (tmp / "sensitivity.json").write_text(json_text(data))
        write_csv(result, tmp / "sensitivity.csv")
        np.savez_compressed(
            tmp / "sensitivity.npz",
            tau=result.tau,
            q_hat=result.q,
            parameters=np.array([r.parameter for r in result.rows]),
            normalised=np.stack([r.normalised for r in result.rows]) if result.rows else np.zeros((0, *result.q.shape)),
        )
        plots = write_plots(result, tmp)
        from equiv_bench.output.html import write_index, write_summary

        write_summary(tmp, sensitivity_page(result, tmp, plots, data.get("sobol")), kind="sensitivity", experiment=result.experiment.name,
                      headline=f"{len(result.table())} parameters ranked", figures=f"budget {result.budget:g} rad")  # fmt: skip
    write_index(results_root)
    return final


def sensitivity_page(result: SensitivityResult, folder: Path, plots: list[Path], sobol: dict[str, Any] | None = None) -> str:
    """The self-contained page of a sensitivity study: the ranking with the tolerance each parameter may have, the plots, Sobol indices."""
    from equiv_bench.output import html
    from equiv_bench.output.pages import file_widths, width_verdicts

    table = result.table()
    widths, actions = width_verdicts(table, file_widths(result.experiment, result.label))
    rows = [
        [r["rank"] if r["kind"] == "pi_group" else f"b{r['rank']}", r["parameter"], r["group"], r["Pi"], r["S_rad_per_100pct"],
         f"{100 * r['allowed_relative']:.3g}%" if r["allowed_relative"] is not None and math.isfinite(r["allowed_relative"]) else "any",
         f"{r['allowed_absolute']:.3g} {r['unit']}".strip() if r["allowed_absolute"] is not None and math.isfinite(r["allowed_absolute"]) else "-",
         w]
        for r, w in zip(table, widths, strict=True)
    ]  # fmt: skip
    sections = [
        html.section(
            "Ranking (Sec. IV.A)",
            note="S = max over tau of |X_j Pi_j|, the change of the nondimensional joint angles per 100% change of the group; allowed = budget / S: "
            "the tolerance the parameter may have on its own (first order).",
            **html.table(
                ["rank", "parameter", "group", "Pi", "S (rad per 100%)", "allowed", "allowed, absolute", "the file's width"],
                rows,
                highlight=[w.endswith("too loose") for w in widths],
            ),
        ),
        html.section("Plots", figures=[(p, p.stem.replace("_", " ")) for p in plots]),
    ]
    if result.skipped:
        sections.append(html.section("Not analysed", pairs=[(s["parameter"], s["reason"]) for s in result.skipped]))
    if sobol:
        srows = [[r["parameter"], r["S1"], r["S1_conf"], r["ST"], r["ST_conf"]] for r in sobol["indices"]]
        sections.append(
            html.section(
                f"Sobol indices ({sobol['runs']} runs, N = {sobol['base_samples']})",
                note=f"{sobol['method']}; +- the half-width of the {sobol['confidence_level']:.0%} bootstrap interval.",
                **html.table(["parameter", "S1", "+-", "ST", "+-"], srows),
                figures=[(folder / "sobol.png", "first-order and total indices with their confidence")],
            )
        )
    sections.append(html.section("Files", links=[("sensitivity.json", "the study as data"), ("sensitivity.csv", "the ranking"),
                                                 ("sensitivity.npz", "X_j(tau) of every group")]))  # fmt: skip
    head = ("TIGHTEN " + actions[0].removeprefix("tighten ")) if actions else f"{len(table)} PARAMETERS RANKED"
    lines = ([f"To do: {'; '.join(actions)} (each alone, first order)."] if actions else
             ["Every width the file gives is within the width its parameter may have alone." if any(w != "-" for w in widths) else
              "The file gives no tolerances to compare with the allowed widths."])
    lines.append(f"Joint-angle budget {result.budget:g} rad; {len(table)} parameters ranked (Sec. IV.A).")
    return html.summary_page(f"Sensitivity: {result.experiment.name}", f"the pi groups of {result.label}, {result.runs} runs",
                             head, "neutral", lines, sections)  # fmt: skip
