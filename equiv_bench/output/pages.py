"""The heads of the summary pages (prediction, identification): their badges, their compared
strip and the links between them, from the data their JSON holds.

A prediction answers two questions that must not share one banner (issue 26): does the
prediction hold within its bound (the largest error over bound of any channel, 1 at the limit),
and is the measured prototype equivalent to the flight arm (the physics verdict, with what
differs)? Each gets its own badge (:func:`equiv_bench.output.outcome.prediction_badges`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from equiv_bench.output import strip
from equiv_bench.output.numbers import sig
from equiv_bench.output.outcome import Badge, prediction_badges

INDEX_LINK = ("../../index.html", "all results (index)")


def _systems(prepared: Any) -> dict[str, dict[str, Any]]:
    return {label: {"name": side.name, "gravity": float(side.gravity)} for label, side in prepared.sides.items()}


def prediction_context(prepared: Any, data: Mapping[str, Any], final: Path, identified: Path | None) -> dict[str, Any]:
    """What ``prediction.json`` adds for its page: both systems (name, gravity), the command, the
    run id, the identification it used (folder, run id, the page's relative link) and the two outcomes."""
    pred, verdict = data["prediction"], data["verdict"]
    worst = max((c["max_error_over_bound"] for c in pred["channels"].values()), default=0.0)
    bound, proto = prediction_badges(pred["within_bound"], worst, verdict["equivalent"], verdict["motion_equivalent"], "; ".join(verdict.get("causes", [])))
    out: dict[str, Any] = {
        "systems": _systems(prepared),
        "command": strip.command_line(),
        "run_id": final.name,
        "outcome": {"bound": bound.to_dict(), "prototype": proto.to_dict(), "largest_error_over_bound": worst},
    }
    if identified is not None:
        identified = Path(identified).resolve()
        page = identified / "report.html"
        out["identification"] = {
            "folder": str(identified),
            "run_id": identified.name,
            "page": os.path.relpath(page, final.resolve()) if page.is_file() else None,
        }
    return out


def prediction_header(data: Mapping[str, Any]) -> tuple[list[Badge], dict[str, Any] | None]:
    """A prediction page's two badges and its compared strip (``None`` for a prediction.json without its systems)."""
    oc = data.get("outcome")
    if oc:
        badges = [Badge(**oc["bound"]), Badge(**oc["prototype"])]
    else:
        pred, verdict = data["prediction"], data["verdict"]
        worst = max((c["max_error_over_bound"] for c in pred["channels"].values()), default=0.0)
        badges = prediction_badges(pred["within_bound"], worst, verdict["equivalent"], verdict["motion_equivalent"], "; ".join(verdict.get("causes", [])))
    if "systems" not in data:
        return badges, None
    pred = data["prediction"]
    links = []
    ident = data.get("identification") or {}
    if ident.get("page"):
        links.append((ident["page"], f"the identification it used ({ident['run_id']})"))
    links.append(INDEX_LINK)
    scales = [("time", f"×{sig(1 / pred['time_scale_flight_over_prototype'], 4)}"), ("torque", f"×{sig(1 / pred['torque_scale_flight_over_prototype'], 4)}")]
    return badges, strip.compared(
        data["systems"],
        scales=scales,
        run_id=str(data.get("run_id", "")),
        command=str(data.get("command", "")),
        versions=data.get("versions", {}),
        links=links,
    )


# ------------------------------------------------------------------ sensitivity: the allowed widths against the file's
def file_widths(experiment: Any, label: str) -> dict[str, float]:
    """Each toleranced parameter's relative width as the experiment file gives it (``tolerances.parameters``;
    an absolute width over the nominal value); ``{}`` when the file gives none or they cannot be read."""
    from equiv_bench.errors import EquivBenchError
    from equiv_bench.experiment.runner import prepare
    from equiv_bench.tolerances.draws import tolerance_specs

    if getattr(experiment, "tolerances", None) is None:
        return {}
    try:
        side = prepare(experiment).sides[label]
        specs = tolerance_specs(experiment, side)
    except (EquivBenchError, KeyError, AttributeError, ValueError):
        return {}
    out = {}
    for t in specs:
        rel = t.width if t.relative else (t.width / abs(t.nominal) if t.nominal else float("inf"))
        out[t.name] = float(rel)
    return out


def width_verdicts(rows: list[Mapping[str, Any]], widths: Mapping[str, float]) -> tuple[list[str], list[str]]:
    """Per ranked row: the file's width and ``ok`` / ``too loose`` against the allowed width (as text),
    and the actions, most sensitive first (``tighten m2 from ±0.5% to ±0.473%``)."""
    cells, actions = [], []
    for r in rows:
        w, allowed = widths.get(r["parameter"]), r.get("allowed_relative")
        if w is None or allowed is None:
            cells.append("-")
            continue
        if w <= allowed:
            cells.append(f"±{sig(100 * w, 3)}%: ok")
        else:
            cells.append(f"±{sig(100 * w, 3)}%: too loose")
            actions.append(f"tighten {r['parameter']} from ±{sig(100 * w, 3)}% to ±{sig(100 * allowed, 3)}%")
    return cells, actions
