"""The reason beside a failing verdict, in the words of the design: which group (or model field)
differs, by how much, and which parameter of the as-built system moved it.

For a system file, a pi group ``Pi_p`` is the parameter ``p`` over the reference quantities
(Eq. 13-15 of the paper); when ``p`` is built with a relative error ``e`` (the experiment's
``errors: {p: e}``), the design needs ``p / (1 + e)`` and the group moves by the same factor.
For an MJCF arm, the model field that breaks the common scale is named with the value the
scaled first system gives (what the design needs) and the value the second system has.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from equiv_bench.output.numbers import percent, readable_quantity, si, sig


def _parse(text: str) -> tuple[float, str] | None:
    try:
        number, _, unit = str(text).strip().partition(" ")
        return float(number), unit
    except ValueError:
        return None


def reasons(report: Mapping[str, Any]) -> list[dict[str, Any]]:
    """What breaks the equivalence, one entry a differing group or model field:
    ``{"what", "system1", "system2", "change", "parameter", "text"}`` (``parameter``: the system
    parameter that moved it, or ``None``)."""
    out: list[dict[str, Any]] = []
    settings = report.get("settings", {})
    groups = {g["name"]: g for g in (report.get("pi_groups") or {}).get("system1", [])}
    for d in report.get("differing_groups", []):
        name, rel = d["group"], d["relative_difference"]
        text = f"{name} {sig(d['system1'], 3)} -> {sig(d['system2'], 3)} ({percent(rel, 2)})"
        param = groups.get(name, {}).get("parameter")
        moved = None
        for label in ("system2", "system1"):
            side = settings.get(label) or {}
            errors = side.get("errors") or {}
            written = (report["systems"][label].get("parameters_as_written") or {}).get(param or "")
            if param in errors and written:
                parsed = _parse(written)
                e = float(errors[param])
                if parsed is not None:
                    value, unit = parsed
                    needs = value / (1 + e)
                    shown = readable_quantity(f"{value!r} {unit}", always=True)
                    wanted = readable_quantity(f"{needs!r} {unit}", always=True)
                    text += f": {param} of {report['systems'][label]['name']} is {shown} ({percent(e, 2)} as built), the design needs {wanted}"
                    moved = param
                break
            if param in (side.get("set") or {}):
                text += f": {param} of {report['systems'][label]['name']} is set to {side['set'][param]}"
                moved = param
                break
        out.append({"what": name, "system1": d["system1"], "system2": d["system2"], "change": rel, "parameter": moved or param, "text": text})
    for m in report.get("differing_model_fields", []):
        label = m.get("label") or f"{m['element']} {m['field']}"
        unit = "kg" if m["field"].endswith("mass") else ""
        value = si(m["actual"], unit) if unit else sig(m["actual"], 4)
        needs = si(m["expected"], unit) if unit else sig(m["expected"], 4)
        text = f"{label}: {value} in system 2, the common scale needs {needs} ({percent(m['relative_difference'], 2)})"
        out.append({"what": label, "system1": m["expected"], "system2": m["actual"], "change": m["relative_difference"],
                    "parameter": label, "text": text})  # fmt: skip
    return out


def reason_lines(report: Mapping[str, Any]) -> list[str]:
    """The reasons as lines for a banner; the verdict's own causes when the report names no group or field."""
    found = [r["text"] for r in reasons(report)]
    return found or [str(c) for c in report.get("verdict", {}).get("causes", [])]
