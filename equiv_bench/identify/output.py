"""Writing identify's and predict's folders: JSON data, the as-built system file, plots, mujoco.sysid's HTML report.

Both use :func:`equiv_bench.files.staged_run_dir`: written under a hidden name and
renamed into place only when complete. An identify folder is self-contained: it holds a copy of
the design (``design.yaml``) beside the as-built system (``as_built.yaml``), so ``predict
--identified FOLDER`` works from a copied folder. The HTML report loads plotly from
``plotly.min.js`` beside it (no network).
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.files import json_text, jsonable, staged_run_dir
from equiv_bench.identify.identify import Identification, optimize_result
from equiv_bench.identify.predict import Prediction
from equiv_bench.output.html import write_index, write_summary
from equiv_bench.output.report import package_versions

PLOTLY_FILE = "plotly.min.js"
#: mujoco.sysid's report (report.html is left to the testbench's own page of a run folder)
SYSID_REPORT = "sysid_report.html"


# ------------------------------------------------------------------ identify
def write_identification(ident: Identification, results_root: Path, flight: dict[str, Any] | None = None) -> Path:
    """``results/<design>/identify-<run-id>/``: identification.json, design.yaml, as_built.yaml, fit.png, sysid_report.html."""
    design = ident.design
    with staged_run_dir(results_root, design.name, prefix="identify-") as (tmp, final):
        data = ident.to_dict() | {"design": design.design_file, "design_source": design.source}
        if flight is not None:
            data["flight"] = flight
        data["versions"] = package_versions() | {"mujoco.sysid": "with mujoco"}
        data["files"] = {"sysid_report": "sysid_report.html", "as_built": design.as_built_file, "design": design.design_file, "fit_plot": "fit.png"}
        design.write(tmp / design.design_file)
        built = ident.values()
        if getattr(ident.problem, "kind", "") == "measured":  # the rotor's inertia is not what a link-side sensor sees: the design's kept
            built = {k: v for k, v in built.items() if not k.endswith(".armature")}
        design.write_as_built(built, tmp / design.as_built_file)
        (tmp / "identification.json").write_text(json_text(data))
        write_fit_plot(ident, tmp / "fit.png")
        write_sysid_report(ident, tmp, flight)
        clean = jsonable(data)
        flagged = sum(1 for p in clean["parameters"] if not p.get("identifiable", True))
        explained = (clean.get("assessment") or {}).get("explained", True)
        head = "identified" if explained else "the model cannot explain the log"
        write_summary(tmp, identification_page(clean, tmp), kind="identify", experiment=ident.design.name,
                      headline=f"{head}{f', {flagged} unidentifiable' if flagged else ''}",
                      css="bad" if not explained else "warn" if flagged else "ok")  # fmt: skip
    write_index(results_root)
    return final


def _series(ident: Identification, log: int, which: str) -> tuple[np.ndarray, np.ndarray]:
    """One log's windows stitched: sample times and ``which`` (measured, identified, design) angles; for measured
    torques, one log's pieces: the torques."""
    if ident.problem.kind == "measured":  # one piece of a log (between its gaps)
        problem = ident.problem
        pick = {"measured": problem.kin[log].tau, "identified": ident.predicted[log], "design": ident.predicted_design[log]}
        return problem.kin[log].t, pick[which]
    idx = [i for i, w in enumerate(ident.problem.windows) if w.log == log]
    t = np.concatenate([ident.problem.windows[i].t for i in idx])
    source = {
        "measured": [ident.problem.windows[i].q for i in idx],
        "identified": [ident.predicted[i] for i in idx],
        "design": [ident.predicted_design[i] for i in idx],
    }
    return t, np.concatenate(source[which])


def write_fit_plot(ident: Identification, path: Path) -> Path:
    """Angles measured, with the identified and the design model, and the residual, for the first log."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = ident.design.n_joints
    names = ident.design.joint_names
    angles = ident.problem.kind == "commanded"
    t, q = _series(ident, 0, "measured")
    _, qi = _series(ident, 0, "identified")
    _, qdz = _series(ident, 0, "design")
    wide = n <= 3  # joints side by side; more joints one under the other
    fig, axes = plt.subplots(2, n, figsize=(6 * n, 6.5), sharex=True, squeeze=False) if wide else plt.subplots(n, 2, figsize=(13, 2.4 * n), sharex=True, squeeze=False)
    for j in range(n):
        ax = axes[0, j] if wide else axes[j, 0]
        ax.plot(t, q[:, j], ".", ms=1.5, color="k", label="measured")
        ax.plot(t, qdz[:, j], lw=0.8, color="#c44e52", alpha=0.8, label="design model")
        ax.plot(t, qi[:, j], lw=0.8, color="#4c72b0", label="identified model")
        ax.set_ylabel(f"{'q' if angles else 'tau'}{j + 1} ({'rad' if angles else 'N m'})")
        ax.set_title(f"{names[j]} (each window from its own start, driven by the logged torque)" if angles
                     else f"{names[j]} (measured joint torque; the models' inverse dynamics of the logged motion)", fontsize=10)  # fmt: skip
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
        r = axes[1, j] if wide else axes[j, 1]
        r.plot(t, (q[:, j] - qi[:, j]) * (1e3 if angles else 1.0), lw=0.5, color="#4c72b0")
        r.set_ylabel(f"q{j + 1} measured - identified (mrad)" if angles else f"tau{j + 1} measured - identified (N m)")
        if wide or j == n - 1:
            r.set_xlabel("t (s)")
            ax.set_xlabel("" if wide else "t (s)")
        r.grid(alpha=0.3)
    residual = ", ".join(f"{x * 1e3:.3g} mrad" for x in ident.residual_rms) if angles else ", ".join(f"{x:.2%}" for x in ident.residual_rms)
    fig.suptitle(f"{ident.design.name}: identification from {Path(ident.logs[0].source).name} (RMS residual {residual})")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _parameter_dicts(ident: Identification) -> tuple[Any, Any, np.ndarray]:
    """``(identified, initial)`` sysid ParameterDicts of the identified unknowns, and their intervals."""
    from mujoco import sysid

    opt, init = sysid.ParameterDict(), sysid.ParameterDict()
    intervals = []
    if ident.problem.kind == "commanded":
        start = dict(zip(ident.problem.names, ident.problem.start_vector()[: ident.problem.P], strict=True))
    else:  # a linear estimate starts from the design
        start = {e.unknown.name: e.unknown.design for e in ident.estimates}
    for e in ident.identified:
        u = e.unknown
        label = f"{u.name} [{u.unit}]" if u.unit else u.name
        p = sysid.Parameter(label, u.design, u.lower, u.upper)
        p.value = np.atleast_1d(e.value)
        opt.add(p)
        q = sysid.Parameter(label, u.design, u.lower, u.upper)
        q.value = np.atleast_1d(start[u.name])
        init.add(q)
        intervals.append(e.interval)
    return opt, init, np.array(intervals)


def write_sysid_report(ident: Identification, folder: Path, flight: dict[str, Any] | None = None) -> Path:
    """mujoco.sysid's HTML report of the fit (its own sections), with plotly from a file beside it."""
    from mujoco import sysid
    from mujoco.sysid.report.builder import ReportBuilder
    from mujoco.sysid.report.sections.base import ReportSection
    from mujoco.sysid.report.sections.covariance import Covariance
    from mujoco.sysid.report.sections.optimization_trace import OptimizationTrace
    from mujoco.sysid.report.sections.parameter_distribution import ParameterDistribution
    from mujoco.sysid.report.sections.parameters import ParametersTable
    from mujoco.sysid.report.sections.signals import SignalReport
    from mujoco.sysid.report.utils import plotly_script_tag
    from plotly import offline

    class Notes(ReportSection):
        """What equiv-bench adds: the unidentifiable flags, what planar motion cannot see, the fit."""

        def __init__(self, items: list[dict[str, str]]) -> None:
            super().__init__(collapsible=True, is_open=True)
            self.items = items

        @property
        def title(self) -> str:
            return "Identifiability and fit"

        @property
        def template_filename(self) -> str:
            return "insights.html"

        def get_context(self) -> dict[str, Any]:
            return {"title": self.title, "insights": self.items}

    data = ident.to_dict()
    items = []
    for e in ident.estimates:
        if not e.identifiable:
            items.append({"type": "warning", "title": f"{e.unknown.name} unidentifiable", "message": e.note})
        elif e.note:
            items.append({"type": "info", "title": e.unknown.name, "message": e.note})
    for name, why in data["not_identifiable_from_planar_motion"].items():
        items.append({"type": "info", "title": f"{name} not seen", "message": f"{why}; kept at its design value"})
    fit = data["fit"]
    if fit["torque"] == "commanded":
        what = (f"{fit['windows']} windows of {fit['window_s']:.3g} s, {fit['samples']} angle samples, RMS residual "
                + ", ".join(f"{k} {v:.3g} rad" for k, v in fit["residual_rms_rad"].items()))  # fmt: skip
    else:
        what = (f"{fit['samples']} samples of measured joint torque in {fit['pieces']} piece(s), RMS residual relative to the torque "
                + ", ".join(f"{k} {v:.2%}" for k, v in fit["residual_rms_relative"].items()))  # fmt: skip
    assessment = data.get("assessment") or {}
    items.append({
        "type": "success" if assessment.get("explained", True) else "warning", "title": "Fit",
        "message": f"{assessment.get('banner', '')} {what}; {fit['iterations']} iterations in {fit['seconds']:.1f} s; "
        f"intervals: {fit['confidence']:.0%}, statistical plus step error",
    })  # fmt: skip
    if flight is not None and "compensation" in flight:
        c = flight["compensation"]
        items.append({"type": "info", "title": "Compensation (Eq. 25) from the identified model", "message": c["compensated"]["verdict"]})
    opt, init, intervals = _parameter_dicts(ident)
    rb = ReportBuilder(f"Identification of {ident.design.name} as built")
    rb.add_section(Notes(items))
    rb.add_section(ParametersTable("Parameters (identified; nominal = design)", opt, init, anchor="parameters"))
    rb.add_section(
        ParameterDistribution(
            "Parameters within their bounds, with their intervals (95% together)",
            opt,
            init,
            confidence_intervals=intervals,
            anchor="distribution",
        )
    )
    names = [e.unknown.name for e in ident.identified]
    order = [ident.free.index(nm) for nm in names]
    rb.add_section(Covariance("Covariance and correlation (statistical)", ident.covariance[np.ix_(order, order)], opt, anchor="covariance"))
    kind = sysid.SignalType.MjStateQPos if ident.problem.kind == "commanded" else sysid.SignalType.MjSensor
    mapping = {f"{'q' if ident.problem.kind == 'commanded' else 'tau'}{j + 1}": (kind, np.array([j])) for j in range(ident.design.n_joints)}
    for k, lg in enumerate(ident.logs):
        ts = {}
        for which in ("measured", "design", "identified"):
            t, q = _series(ident, k, which)
            ts[which] = sysid.TimeSeries(t, q, mapping)
        what = "Angles" if ident.problem.kind == "commanded" else "Measured joint torques"
        rb.add_section(SignalReport(f"{what}: {Path(lg.source).name}", None, ts_dict=ts, max_datapoints=3000))  # type: ignore[arg-type]
    res = optimize_result(ident)
    if res.extras.get("objective"):
        rb.add_section(
            OptimizationTrace(
                "Optimization trace (last fit)",
                res.extras["objective"],
                res.extras["candidate"],
                opt.get_bounds(),
                opt.get_non_frozen_parameter_names(),
            )
        )
    from equiv_bench.output.sysid_page import offline_report

    html = offline_report(rb.build().replace(plotly_script_tag(), f'<script src="{PLOTLY_FILE}"></script>'))
    (folder / PLOTLY_FILE).write_text(offline.get_plotlyjs())
    path = folder / SYSID_REPORT
    path.write_text(html, encoding="utf-8")
    return path


# ------------------------------------------------------------------ predict
def write_prediction(pred: Prediction, results_root: Path, identified: Path | None = None) -> Path:
    """``results/<experiment>/predict-<run-id>/``: prediction.json, prediction.csv (flight-arm units), prediction.png
    (``identified``: the identify folder the bound came from, named in prediction.json and linked from the page)."""
    from equiv_bench.output.pages import prediction_context

    exp = pred.prepared.experiment
    with staged_run_dir(results_root, exp.name, prefix="predict-") as (tmp, final):
        data = pred.to_dict() | {"versions": package_versions(), "files": {"csv": "prediction.csv", "plot": "prediction.png"}}
        data |= prediction_context(pred.prepared, data, final, identified)
        (tmp / "prediction.json").write_text(json_text(data))
        write_prediction_csv(pred, tmp / "prediction.csv")
        write_prediction_plot(pred, tmp / "prediction.png")
        clean = jsonable(data)
        ok = clean["prediction"]["within_bound"]
        write_summary(tmp, prediction_page(clean, tmp), kind="predict", experiment=exp.name,
                      headline="within its bound" if ok else "OUTSIDE its bound", css="ok" if ok else "bad",
                      outcome=clean["outcome"]["bound"]["head"].lower(), outcome_css=clean["outcome"]["bound"]["css"],
                      figures=", ".join(f"{c} {v['max_error_over_bound']:.2f} of bound" for c, v in clean["prediction"]["channels"].items()))  # fmt: skip
    write_index(results_root)
    return final


def write_prediction_csv(pred: Prediction, path: Path) -> Path:
    """The flight arm's predicted motion in its own units, its bound, and its own simulation."""
    comp = pred.result.comparison
    refs = pred.prepared.sides["system1"].refs
    nd1 = pred.result.nondimensional["system1"]
    keep = np.isin(nd1["tau"], comp.tau)
    scale = {"q": 1.0, "qd": refs.Omega, "torque": refs.torque}
    unit = {"q": "rad", "qd": "rad/s", "torque": "N*m"}
    name = {"q": "q", "qd": "qd", "torque": "tau"}
    n = nd1["q"].shape[1]
    cols: list[tuple[str, np.ndarray]] = [("t [s]", comp.tau / refs.Omega)]
    for c in ("q", "qd", "torque"):
        for j in range(n):
            base = f"{name[c]}{j + 1}"
            cols.append((f"{base} [{unit[c]}]", comp.system2_on_grid[c][:, j] * scale[c]))
            cols.append((f"{base}_bound [{unit[c]}]", pred.bound[c][:, j] * scale[c]))
            cols.append((f"{base}_simulated [{unit[c]}]", nd1[c][keep][:, j] * scale[c]))
    with path.open("w", newline="") as f:
        f.write(f"# the flight arm {pred.prepared.sides['system1'].name} predicted from {pred.log.source}; "
                "x = predicted (the log mapped by the scale factors), x_bound = bound on |predicted - simulated|, x_simulated = its own simulation\n")  # fmt: skip
        w = csv.writer(f)
        w.writerow([c[0] for c in cols])
        w.writerows(zip(*(c[1].tolist() for c in cols), strict=True))
    return path


def write_prediction_plot(pred: Prediction, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    comp = pred.result.comparison
    nd1 = pred.result.nondimensional["system1"]
    keep = np.isin(nd1["tau"], comp.tau)
    n = nd1["q"].shape[1]
    fig, axes = plt.subplots(3, n, figsize=(6 * n, 10), sharex=True, squeeze=False)
    tau = comp.tau
    for j in range(n):
        _band(axes[0, j], tau, nd1["q"][keep][:, j], pred.bound["q"][:, j], comp.system2_on_grid["q"][:, j], rf"$\hat q_{j + 1}$ (rad)")
        axes[0, j].set_title(f"joint {j + 1}")
        e = axes[1, j]
        # linear: the margin between the error and its bound is what this row is read for (a log axis hid it)
        e.plot(tau, pred.error["q"][:, j], color="k", lw=0.8, label="|predicted - simulated|")
        e.plot(tau, pred.bound["q"][:, j], color="#c44e52", lw=1.2, label="bound")
        e.plot(tau, pred.first_order["q"][:, j], color="#4c72b0", lw=0.8, ls="--", label="first order (sensitivity x deviation)")
        e.plot(tau, pred.monte_carlo["q"][:, j], color="#55a868", lw=0.8, ls=":", label=f"Monte Carlo ({pred.samples} prototypes)")
        e.set_ylim(bottom=0)
        e.set_ylabel("angle error (rad)")
        e.grid(alpha=0.3)
        e.legend(fontsize=8)
        # the torque: the logged one mapped by the torque scale against the flight arm's own
        _band(axes[2, j], tau, nd1["torque"][keep][:, j], pred.bound["torque"][:, j], comp.system2_on_grid["torque"][:, j],
              rf"torque $\hat u_{j + 1}$ (nondimensional)")  # fmt: skip
        axes[2, j].set_xlabel(r"nondimensional time $\tau = \Omega t$")
    fig.suptitle(f"{pred.prepared.experiment.name}: the flight arm predicted from {Path(pred.log.source).name}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _band(ax: Any, tau: np.ndarray, simulated: np.ndarray, bound: np.ndarray, predicted: np.ndarray, label: str) -> None:
    """One channel of one joint: the flight arm's simulation with its bound as a band, the prediction over it."""
    ax.fill_between(tau, simulated - bound, simulated + bound, color="#c44e52", alpha=0.2, label="flight simulation +- bound")
    ax.plot(tau, simulated, color="#c44e52", lw=1, label="flight arm, simulated")
    ax.plot(tau, predicted, color="k", lw=0.8, label="predicted from the prototype log")
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


# ------------------------------------------------------------------ pages (report.html, issue 16)
def _fmt(x: Any, spec: str = ".6g") -> str:
    return "-" if x is None else format(x, spec) if isinstance(x, (int, float)) else str(x)


def identification_page(data: dict[str, Any], folder: Path) -> str:
    """The self-contained page of an identify folder: parameters identified vs design with their
    intervals (unidentifiable ones flagged), what planar motion cannot see, the pi groups against
    the flight arm ranked by effect, the compensation check, the fit plot, links to sysid's report."""
    from equiv_bench.output import html
    from equiv_bench.output.numbers import with_interval

    params = data["parameters"]
    flagged = [p for p in params if not p.get("identifiable", True)]
    files = data.get("files") or {}
    fit = data["fit"]
    residual = (", ".join(f"{k} {v:.3g} rad" for k, v in fit["residual_rms_rad"].items()) if "residual_rms_rad" in fit
                else ", ".join(f"{k} {v:.2%} of the torque" for k, v in fit["residual_rms_relative"].items()))  # fmt: skip
    assessment = data.get("assessment") or {}
    lines = [
        *([assessment["banner"]] if assessment.get("banner") else []),
        f"{sum(1 for p in params if p.get('identifiable', True))} parameters identified from {len(data['logs'])} log(s), "
        f"{len(flagged)} flagged unidentifiable and held at the design value; RMS residual {residual}",
        f"Intervals: {fit['confidence_meaning']}.",
    ]
    rows, marks = [], []
    for p in params:
        ident = p.get("identified")
        rows.append([
            p["parameter"], p.get("unit", ""), p.get("design"), with_interval(ident, p.get("interval")) if ident is not None else "unidentifiable",
            f"{100 * p['relative_change']:+.3f}%" if p.get("relative_change") is not None and p.get("design") else ("new (designed at 0)" if ident is not None else "-"),
            p.get("note", ""),
        ])  # fmt: skip
        marks.append(
            ident is None or (p.get("relative_change") is not None and abs(p["relative_change"]) > (p.get("relative_interval") or 0))
        )
    sections = [
        html.section(
            "Parameters: identified against the design",
            note="Highlighted: unidentifiable, or changed by more than its interval.",
            **html.table(["parameter", "unit", "design", "identified ± interval", "change", "note"], rows, highlight=marks),
        ),
        html.section("Not seen by the motion", pairs=sorted(data.get("not_identifiable_from_planar_motion", {}).items())),
    ]
    val = data.get("validation")
    if val:  # the held-out part: what decides whether the model is any better than the design
        rel = val["relative"]
        what = ("torque residual over the measured torque's RMS" if val.get("residual", "").startswith("joint torque")
                else "joint-angle error of forward runs over the angles' spread")  # fmt: skip
        rows_v = [[j, f"{n:.2%}", f"{i:.2%}", "yes" if i < n else "NO"] for j, n, i in zip(val["joints"], rel["nominal"], rel["identified"], strict=True)]
        rows_v.append(["overall", f"{rel['overall']['nominal']:.2%}", f"{rel['overall']['identified']:.2%}",
                       "yes" if rel["overall"]["identified"] < rel["overall"]["nominal"] else "NO"])  # fmt: skip
        sections.insert(0, html.section(
            f"Validation on the last {val['fraction']:.0%} of the log (never fitted)",
            note=f"Per joint, the {what} of the design (nominal) and of the identified model.",
            **html.table(["joint", "nominal", "identified", "identified better"], rows_v, highlight=[r[3] == "NO" for r in rows_v]),
        ))  # fmt: skip
    elif data.get("validation_skipped"):
        lines.append(f"Validation skipped: {data['validation_skipped']}")
    read = data.get("logs_as_read") or []
    if read:
        sections.append(html.section("The logs as read", pairs=[(Path(r["source"]).name, f"{r['rows']} rows, {r['stale_rows_dropped']} stale rows dropped, "
                                                              f"{len(r['gaps_s'])} gap(s), angles every {1e3 * r['angle_period_s']['median']:.3g} ms"
                                                              f"{' (jittered)' if r['jittered'] else ''}") for r in read if "rows" in r]))  # fmt: skip
    flight = data.get("flight")
    if flight:
        groups = flight["pi_groups"]
        sections.append(
            html.section(
                f"Pi groups of the as-built prototype against the flight arm {flight['flight_arm']}",
                note="Ranked by their first-order effect on the nondimensional joint angles (Sec. IV.A sensitivity times the deviation).",
                **html.table(
                    ["rank", "group", "form", "flight", "as built", "deviation", "± interval", "effect on q_hat (rad)"],
                    [
                        [
                            g.get("rank"),
                            g["group"],
                            g["form"],
                            g["flight"],
                            g["as_built"],
                            g["deviation"],
                            g.get("interval"),
                            g.get("effect_q_hat_rad"),
                        ]
                        for g in groups
                    ],
                    highlight=[g.get("rank") == 1 for g in groups],
                ),
            )
        )
        comp = flight.get("compensation")
        if comp:
            sections.append(html.section("Compensation (Eq. 25) from the identified model",
                                         pairs=[(k.replace("_", " "), v["verdict"] if isinstance(v, dict) and "verdict" in v else v) for k, v in comp.items()]))  # fmt: skip
    sections.append(
        html.section(
            "Fit",
            pairs=[
                (k.replace("_", " "), _fmt(v) if not isinstance(v, dict) else ", ".join(f"{a} {_fmt(b, '.3g')}" for a, b in v.items()))
                for k, v in fit.items()
            ],
            figures=[(folder / "fit.png", "measured angles, the design and the identified model, and the residual")],
            links=[
                (SYSID_REPORT, "mujoco.sysid's report of the fit (interactive; beside this page)"),
                (files.get("as_built", "as_built.yaml"), "the as-built model"),
                (files.get("design", "design.yaml"), "the design it started from"),
                ("../../index.html", "all results (index)"),
            ],
        )
    )
    explained = assessment.get("explained", True)
    head = ("IDENTIFIED" if explained else "THE MODEL CANNOT EXPLAIN THE LOG") + (f", {len(flagged)} UNIDENTIFIABLE" if flagged else "")
    css = "bad" if not explained else "warn" if flagged else "ok"
    return html.summary_page(f"Identification: {data['as_built_name']}", f"from {', '.join(Path(lg['source']).name for lg in data['logs'])}",
                             head, css, lines, sections)  # fmt: skip


def prediction_page(data: dict[str, Any], folder: Path) -> str:
    """The self-contained page of a predict folder: the bound against the error per channel, the
    verdict of the measured prototype against the flight arm's simulation, the plot."""
    from equiv_bench.output import html

    pred = data["prediction"]
    ok = pred["within_bound"]
    chans = pred["channels"]
    lines = [
        f"The flight arm {pred['flight_arm']} predicted from {Path(data['log']['source']).name}: time x{pred['time_scale_flight_over_prototype']:.6g}, "
        f"torque x{pred['torque_scale_flight_over_prototype']:.6g}.",
        "Measured prototype against the flight arm's own simulation: " + data["verdict"]["text"],
    ]
    sections = [
        html.section(
            "Prediction error against its bound",
            note=f"Bound: {pred['bound']} ({pred['monte_carlo_samples']} Monte Carlo prototypes).",
            **html.table(
                ["channel", "max |predicted - simulated|", "max bound", "first order", "Monte Carlo", "max error / bound", "within"],
                [
                    [
                        c,
                        v["max_error"],
                        v["max_bound"],
                        v["max_first_order_bound"],
                        v["max_monte_carlo_bound"],
                        v["max_error_over_bound"],
                        v["within_bound"],
                    ]
                    for c, v in chans.items()
                ],
                highlight=[not v["within_bound"] for v in chans.values()],
            ),
        ),
        html.section(
            "Plot",
            figures=[
                (
                    folder / "prediction.png",
                    "the flight arm simulated with its bound, the prediction from the prototype's log, and the error against the bound",
                )
            ],
            links=[("prediction.csv", "the prediction in the flight arm's units, with its bound and the simulation")],
        ),
    ]
    from equiv_bench.output.pages import prediction_header

    head = "PREDICTION WITHIN ITS BOUND" if ok else "PREDICTION OUTSIDE ITS BOUND"
    badges, compared = prediction_header(data)
    return html.summary_page(f"Prediction: {data['experiment']}", f"from {Path(data['log']['source']).name}", head, "ok" if ok else "bad",
                             lines, sections, badges=badges, compared=compared)  # fmt: skip
