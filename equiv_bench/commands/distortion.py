"""``design FILE --experiment EXP`` for a design space (catalogues, bounds, fixed scale factors): the buildable prototype."""

from __future__ import annotations

import argparse

from equiv_bench.files import staged_run_dir, write_text
from equiv_bench.output.tables import format_table, print_json


def _pct(x: float | None) -> str:
    return "" if x is None else f"{x:+.2%}"


def cmd_design_space(args: argparse.Namespace) -> int:
    """Search the design space, verify by simulation, write the results folder (and the system file with --write)."""
    from equiv_bench.distortion.design import design_distorted
    from equiv_bench.distortion.page import write_design_page
    from equiv_bench.experiment.files import load_experiment
    from equiv_bench.files import json_text
    from equiv_bench.similitude.design import load_space

    space = load_space(args.design)
    exp = load_experiment(args.experiment) if args.experiment else None
    from equiv_bench.commands.arguments import write_target

    target = write_target(args, space.output)
    if not args.json:
        print(f"searching {space.combinations} catalogue combinations of {args.design}" + (f" for {exp.name}" if exp else " (no --experiment: least distortion)"), flush=True)
    from equiv_bench.progress import progress_bar
    from equiv_bench.similitude.catalogue import groups_of

    n = len(groups_of(space.system1)) if exp is not None else 0
    with progress_bar(n, "sensitivities", exp is not None and not args.no_progress and not args.json) as bar:
        design = design_distorted(space, exp, progress=bar.update)
    data = design.to_dict()
    with staged_run_dir(args.results, space.name, "design-") as (tmp, final):
        write_text(tmp / "design.json", json_text(data | {"run_dir": str(final)}))
        design.system2.write(tmp / "prototype.yaml")
        write_design_page(design, tmp / "report.html")
    data["run_dir"] = str(final)
    if target is not None:
        design.system2.write(target)
    if args.json:
        print_json(data)
        return 0
    print("chosen parts: " + ", ".join(f"{k} = {v}" for k, v in data["chosen_parts"].items()))
    rows = []
    for r in data["groups"]:
        if not r["distorted"]:
            continue
        cost = r["cost"]
        rows.append((r["group"], r["set_by"], r["value"], _pct(r["distortion"]), *(f"{cost[c]:.3g}" if c in cost else "" for c in ("q", "qd", "torque"))))
    if design.response is None:
        print(format_table(["distorted group", "set by", "prototype value", "distortion"], [r[:4] for r in rows]))
        print("(no --experiment: the largest distortion of any group is minimised, each group alike)")
    else:
        print(format_table(["distorted group", "set by", "prototype value", "distortion", "cost q", "cost qd", "cost torque"], rows))
        print("(cost: the group's distortion alone, first order: max over the run of |X_j delta_j| / the channel's scale)")
    if design.response is not None:
        pred, sim = data["predicted"]["per_channel"], data["simulated"]
        print(format_table(["channel", "predicted deviation (first order)", "simulated", "predicted / simulated"],
                           [(c, f"{pred[c]:.4g}", f"{sim[c]:.4g}", f"{pred[c] / sim[c]:.3f}" if sim[c] else "") for c in pred]))  # fmt: skip
        comp = data["compensation"]
        if comp.get("needed"):
            print(f"compensation (Eq. 25) on the distorted groups: q deviation {comp['without']['q']:.3g} -> {comp['with']['q']:.3g} "
                  f"({comp['motion_removed']['q']:.2%} removed), qd {comp['without']['qd']:.3g} -> {comp['with']['qd']:.3g}; torque differs from "
                  f"the flight arm's by {comp['with']['torque']:.3g} of its scale (uncompensated {comp['without']['torque']:.3g}), peak torque "
                  f"x{comp['torque_cost']['peak_ratio_with_over_without']:.3f}")  # fmt: skip
    ups = data["runner_ups"]
    if ups:
        print("runner-ups:")
        for u in ups:
            sim = f", simulated {max(u['simulated'].values()):.4g}" if u["simulated"] else ""
            print("  " + ", ".join(f"{k} = {v}" for k, v in u["parts"].items()) + f": predicted {u['predicted']:.4g}{sim}")
    print(f"wrote {final}" + (f" and {target}" if target else ""))
    return 0
