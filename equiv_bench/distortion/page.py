"""``report.html`` of a distorted design and of a corrected prediction, as an engineer reads them.

The design's page: the parts chosen, every distorted group with its distortion and its cost in
deviation, the first-order prediction beside the simulation, the compensation (Eq. 25), the
runner-ups, and the flight arm's angles beside the prototype's. The prediction's page (from
:mod:`equiv_bench.identify.corrected`): the corrected and uncorrected predictions of the flight
arm's joint angles against its own simulation, and the corrected one's error against its bound.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.files import write_text
from equiv_bench.output.html import section, summary_page, table


def _angles_plot(path: Path, tau: np.ndarray, curves: dict[str, np.ndarray], title: str, error: dict[str, np.ndarray] | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = 2 if error else 1
    fig, axes = plt.subplots(rows, 1, figsize=(9, 3.4 * rows), squeeze=False)
    ax = axes[0][0]
    styles = ["-", "--", ":", "-."]
    for k, (label, y) in enumerate(curves.items()):
        for j in range(y.shape[1]):
            ax.plot(tau, y[:, j], styles[k % 4], lw=1.4 if k == 0 else 1.1, label=f"{label}, q{j + 1}")
    ax.set(title=title, xlabel="tau = Omega t", ylabel="q [rad]")
    ax.legend(fontsize=7, ncol=2)
    if error:
        ax2 = axes[1][0]
        for k, (label, y) in enumerate(error.items()):
            ax2.semilogy(tau, np.maximum(y.max(axis=1), 1e-12), styles[k % 4], label=label)
        ax2.set(title="difference in q (max over joints) from the flight arm's simulation", xlabel="tau", ylabel="|error| [rad]")
        ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_design_page(design: Any, path: Path) -> Path:
    """The design's ``report.html`` (and ``angles.png`` beside it)."""
    data = design.to_dict()
    sections = [section("Chosen parts", note="catalogue and bounded parameters of the prototype; every other parameter matches its pi group",
                        pairs=list(data["chosen_parts"].items()) + [(f"scale factor {k}", f"{v:.6g}") for k, v in data["scales"].items()])]  # fmt: skip
    rows = [(r["group"], r["form"], r["set_by"], r["value"], r["flight"], r["prototype"], f"{r['distortion']:+.3%}",
             *(r["cost"].get(c) for c in ("q", "qd", "torque"))) for r in data["groups"] if r["distorted"]]  # fmt: skip
    sections.append(section("Distorted groups", note="cost: the group's distortion alone, first order (max over the run of |X_j delta_j| / the channel's scale)",
                            **table(["group", "form", "set by", "prototype value", "Pi flight", "Pi prototype", "distortion", "cost q", "cost qd", "cost torque"], rows)))  # fmt: skip
    if data["simulated"]:
        pred, sim = data["predicted"]["per_channel"], data["simulated"]
        sections.append(section("Predicted against simulated deviation", note=data["objective"] + "; simulated: the prototype's own MJCF against the flight arm's, run's relative error",
                                **table(["channel", "predicted (first order)", "simulated", "predicted / simulated"], [(c, pred[c], sim[c], pred[c] / sim[c] if sim[c] else None) for c in pred])))  # fmt: skip
        comp = data["compensation"]
        if comp.get("needed"):
            sections.append(section("Compensation (Eq. 25) on the distorted groups", note=comp["note"],
                                    **table(["", "q deviation", "qd deviation", "torque deviation", "peak torque [N m]"],
                                            [(k, comp[k]["q"], comp[k]["qd"], comp[k]["torque"], comp[k]["peak_torque_prototype"]) for k in ("without", "with")])))  # fmt: skip
    ups = [(", ".join(f"{k}={v}" for k, v in u["parts"].items()), u["predicted"], max(u["simulated"].values()) if u["simulated"] else None) for u in data["runner_ups"]]
    sections.append(section("Runner-ups", **table(["parts", "predicted deviation", "simulated deviation"], ups)))
    figures = []
    if design.result is not None:
        nd = design.result.nondimensional
        tau = nd["system1"]["tau"]
        q2 = np.stack([np.interp(tau, nd["system2"]["tau"], nd["system2"]["q"][:, j]) for j in range(nd["system2"]["q"].shape[1])], axis=1)
        figures.append((_angles_plot(path.with_name("angles.png"), tau, {"flight arm": nd["system1"]["q"], "prototype (distorted)": q2}, "nondimensional joint angles",
                                     {"|prototype - flight arm|": np.abs(q2 - nd["system1"]["q"])}), "the flight arm and the chosen prototype"))
        sections.append(section("Angles", figures=figures))
    sim = data["simulated"]
    head = "predicted deviation" if design.response is not None else "largest distortion |ln Pi(2) / Pi(1)|"
    lines = [f"{head} {data['predicted']['max']:.4g}" + (f", simulated {max(sim.values()):.4g}" if sim else ""),
             f"{len(data['distorted_groups'])} distorted groups"]  # fmt: skip
    page = summary_page(f"Design {design.space.name}", data["design"], "DISTORTED PROTOTYPE", "neutral", lines, sections)
    return write_text(path, page)


def write_prediction_page(corrected: Any, path: Path) -> Path:
    """The corrected prediction's ``report.html`` (and ``corrected.png`` beside it)."""
    d = corrected.to_dict()
    rows = [(c, v["max_error_uncorrected"], v["max_error_corrected"], v["improvement"], v["max_bound"], v["within_bound"]) for c, v in d["channels"].items()]
    fig = _angles_plot(path.with_name("corrected.png"), corrected.tau,
                       {"flight arm (own simulation)": corrected.flight["q"], "corrected prediction": corrected.corrected["q"], "uncorrected (scaled log)": corrected.uncorrected["q"]},
                       "the flight arm's joint angles, predicted from the distorted prototype's log",
                       {"uncorrected": corrected.error_uncorrected["q"], "corrected": corrected.error_corrected["q"], "bound": corrected.bound["q"]})  # fmt: skip
    sections = [
        section("Corrected against uncorrected", note=d["source_why"], **table(["channel", "max error uncorrected", "max error corrected", "uncorrected / corrected", "max bound", "within bound"], rows)),
        section("Joint angles", figures=[(fig, "flight arm, corrected and uncorrected predictions; below, the errors and the bound")]),
        section("Distorted groups", **table(["group", "distortion", "effect on q (first order)"], [(g["group"], f"{g['distortion']:+.3%}", g["effect_q"]) for g in d["distorted_groups"]])),
    ]
    ok = d["within_bound"]
    lines = [f"q: uncorrected {d['channels']['q']['max_error_uncorrected']:.3g}, corrected {d['channels']['q']['max_error_corrected']:.3g} ({d['channels']['q']['improvement']:.3g}x closer)"]
    page = summary_page(f"Corrected prediction: {d['experiment']}", d["log"], "WITHIN BOUND" if ok else "OUTSIDE BOUND", "ok" if ok else "bad", lines, sections)
    return write_text(path, page)
