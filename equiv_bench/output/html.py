"""Self-contained HTML pages that people read: one per run, and ``results/index.html``.

A page opens from disk with no network: the CSS is inline and the plots are embedded (PNG as
``data:`` URIs); the video, when there is one, is linked beside the page by a relative path, so a
copied run folder still works on another machine. Templates are jinja2 files in
``equiv_bench/output/templates`` (autoescaped). The page holds the verdict banner, every channel
against its tolerance, the plots (with the paper's figure numbers in their captions where the
experiment declares them), the experiment's settings, both systems' parameters as written, the
pi groups side by side with those that differ highlighted (or, for MJCF arms, the model fields
that break the scale), the scale factors and the files of the run.
"""

from __future__ import annotations

import base64
import json
import math
import re
import sys
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path
from typing import Any

import jinja2

from equiv_bench.files import json_text, write_text

#: The page of a run folder.
PAGE = "report.html"
#: The listing of every result under a results root.
INDEX = "index.html"
#: What a sweep's, sensitivity study's, identification's or prediction's folder says of itself for the index.
DESCRIPTOR = "page.json"


@cache
def environment() -> jinja2.Environment:
    """The templates, autoescaped (a name or a value from a file cannot inject markup)."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(Path(__file__).with_name("templates")),
        autoescape=jinja2.select_autoescape(("html",)),
        undefined=jinja2.StrictUndefined,
    )


#: The media type of each kind of embedded file.
MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg"}


def data_uri(path: Path, mime: str | None = None) -> str:
    """A file as a ``data:`` URI, so the page needs nothing beside it."""
    mime = mime or MIME.get(Path(path).suffix.lower(), "application/octet-stream")
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def human_size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000  # type: ignore[assignment]
    return f"{n} B"


def banner(equivalent: bool, motion: bool) -> dict[str, str]:
    if equivalent:
        return {"head": "EQUIVALENT", "css": "ok"}
    if motion:
        return {"head": "NOT EQUIVALENT (the motion agrees)", "css": "warn"}
    return {"head": "NOT EQUIVALENT", "css": "bad"}


def _compact(value: Any) -> Any:
    """A settings mapping without its unset (None) entries, for reading."""
    if isinstance(value, dict):
        return {k: _compact(v) for k, v in value.items() if v is not None}
    return value


def _settings(report: Mapping[str, Any]) -> list[tuple[str, str]]:
    s = _compact(report["settings"])
    ctrl = report["controller"]
    rows = [
        (
            "controller",
            f"{ctrl['kind']}, designed on {ctrl['designed_on']}" + (", with compensation (Eq. 25)" if ctrl["compensation"] else ""),
        ),
        ("reference", json.dumps(s["reference"])),
        ("duration", json.dumps(s["duration"])),
        ("tolerance", ", ".join(f"{k} {v:g}" for k, v in report["tolerance"].items())),
    ]
    for label in ("system1", "system2"):
        side = report["systems"][label]
        gains = ", ".join(f"{k} = {', '.join(f'{x:.6g}' for x in v)} {side['gain_units'][k]}" for k, v in side["gains"].items())
        rows.append((f"{label}: gains", gains or "none"))
        rows.append(
            (
                f"{label}: step, hold, steps",
                f"{side['timestep_s']:.6g} s, {side['sample_steps']} step(s), {side['steps']} steps ({side['loop']}, {side['integrator']})",
            )
        )
    return rows


#: A number written with more digits than a reader can use (a designed system's values are
#: computed, e.g. 0.20457818181818188): shown to 10 significant digits (report.json keeps them all).
_LONG_NUMBER = re.compile(r"(?<![\w.])[-+]?\d*\.\d{11,}(?:[eE][-+]?\d+)?")


def _readable(text: str) -> str:
    return _LONG_NUMBER.sub(lambda m: format(float(m.group(0)), ".10g"), text)


def _parameters(report: Mapping[str, Any]) -> list[dict[str, str]]:
    s1, s2 = report["systems"]["system1"], report["systems"]["system2"]
    if s1.get("parameters_as_written") is not None:
        p1, p2 = s1["parameters_as_written"], s2["parameters_as_written"]
        return [{"name": n, "system1": _readable(p1.get(n, "-")), "system2": _readable(p2.get(n, "-"))} for n in dict.fromkeys([*p1, *p2])]
    rows = [{"name": "controlled joints", "system1": ", ".join(s1["joints"]), "system2": ", ".join(s2["joints"])}]
    rows.append({"name": "actuation", "system1": s1["actuation"], "system2": s2["actuation"]})
    rows.append({"name": "as-built errors", "system1": json.dumps(s1["model_errors"]), "system2": json.dumps(s2["model_errors"])})
    rows.append({"name": "gravity", "system1": f"{s1['gravity']:.6g} m/s^2", "system2": f"{s2['gravity']:.6g} m/s^2"})
    return rows


def _pi_groups(report: Mapping[str, Any]) -> list[dict[str, Any]]:
    if not report.get("pi_groups"):
        return []
    differing = {d["group"]: d["relative_difference"] for d in report["differing_groups"]}
    g2 = {g["name"]: g for g in report["pi_groups"]["system2"]}
    rows = []
    for g in report["pi_groups"]["system1"]:
        other = g2.get(g["name"], {"value": float("nan")})
        rel = differing.get(g["name"])
        rows.append(
            {
                "name": g["name"],
                "form": g["form"],
                "value1": g["value"],
                "value2": other["value"],
                "differs": rel is not None,
                "difference": f"{rel:+.3%}" if rel is not None else "",
            }
        )
    return rows


def run_page(report: Mapping[str, Any], folder: Path) -> str:
    """The HTML of a run folder's page, from its ``report.json`` data and the files beside it."""
    verdict = report["verdict"]
    judged = list(verdict["channels"].values())
    labels = {"tip": "tip position", "command": "controller command"}
    other = [
        {"quantity": labels.get(c, c), "max_abs": e["max_abs"], "scale": e["scale"], "relative": e["relative"]}
        for c, e in report["errors"].items()
        if c not in verdict["channels"]
    ]
    plots = [
        {"src": data_uri(folder / p["file"]), "caption": p["caption"][0].upper() + p["caption"][1:], "paper_figure": p.get("paper_figure")}
        for p in report.get("plots", [])
        if (folder / p["file"]).is_file()
    ]
    video = folder / "video.mp4"
    info = json.loads((folder / "video.json").read_text()) if (folder / "video.json").is_file() else {}
    sc = report["scale_factors"]
    files = sorted((p.name, human_size(p.stat().st_size)) for p in folder.iterdir() if p.is_file() and not p.name.startswith("."))
    settings = report["settings"]
    return (
        environment()
        .get_template("run.html")
        .render(
            exp={"name": report["experiment"], "description": settings.get("description", "")},
            source=Path(report["source"]).name,
            verdict=verdict,
            banner=banner(verdict["equivalent"], verdict["motion_equivalent"]),
            expectation=report["expectation_met"],
            expected=report["expect_equivalent"],
            channels=judged,
            other_channels=other,
            plots=plots,
            video=video.name if video.exists() else None,
            video_notes=_video_notes(info),
            keyframes=[{"src": data_uri(k)} for k in sorted(folder.glob("keyframe_*.png"))],
            settings=_settings(report),
            names={label: report["systems"][label]["name"] for label in ("system1", "system2")},
            parameters=_parameters(report),
            pi_groups=_pi_groups(report),
            fields=[
                {"label": f"{m['element']} {m['field'].split('_', 1)[1]}[{m['index']}]", "change": f"{100 * m['relative_difference']:+.2f}%", **m}
                | {"relative": m["relative_difference"]}
                for m in report.get("differing_model_fields", [])
            ],
            scales=[(k, sc["system2_over_system1"][k], sc["system1_over_system2"][k]) for k in sc["system2_over_system1"]],
            files=files,
            version=report["versions"].get("equiv-bench", ""),
            created=report["created"],
        )
    )


def _video_notes(info: Mapping[str, Any]) -> list[str]:
    """What the video's ``video.json`` says a reader should know: the layout, the magnification, how far the two systems' pictures differ."""
    if not info:
        return []
    notes = []
    if info.get("layout"):
        notes.append(
            f"Layout: {info['layout']}"
            + (" (system 2 a blue ghost over system 1 in amber: grey where they coincide)" if info["layout"] == "overlay" else "")
        )
    magnification = info.get("magnification") or {}
    if magnification.get("caption"):
        notes.append(str(magnification["caption"]))
    diff = info.get("difference") or {}
    if "arm_pixels_one_system_only" in diff:
        notes.append(
            f"Pixels of the arms covered by only one system: {100 * diff['arm_pixels_one_system_only']:.3g}% over the clip, "
            f"{100 * diff['worst_frame_arm_pixels_one_system_only']:.3g}% in the worst frame (mean difference {diff['mean_abs_diff']:.2g} of 255)"
        )
    return notes


def write_run_page(folder: Path) -> Path:
    """(Re)write ``folder/report.html`` from the folder's ``report.json`` and files (after a render, too)."""
    report = json.loads((folder / "report.json").read_text())
    return write_text(folder / PAGE, run_page(report, folder))


# ------------------------------------------------------------------ the index
class _ForeignFolderError(ValueError):
    """A result folder's JSON that is not what equiv-bench writes (the index skips the folder)."""


def _text(data: dict[str, Any], key: str, default: str = "") -> str:
    value = data.get(key, default)
    if not isinstance(value, str):
        raise _ForeignFolderError(f"{key} is not text")
    return value


def _when(data: dict[str, Any]) -> tuple[str, float]:
    order = data.get("created_unix", 0.0)
    if isinstance(order, bool) or not isinstance(order, (int, float)) or not math.isfinite(order):
        raise _ForeignFolderError("created_unix is not a number")
    return _text(data, "created")[:19].replace("T", " "), float(order)


def _index_row(folder: Path, root: Path) -> dict[str, Any] | None:
    """One row of the index from a result folder's JSON (a run's report, a sweep's or sensitivity's summary);
    ``None`` for a folder without one. A JSON file that is not what equiv-bench writes is :class:`_ForeignFolderError`."""
    for name, kind in (("report.json", "run"), (DESCRIPTOR, None)):
        path = folder / name
        if not path.is_file():
            continue
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise _ForeignFolderError(f"{name} cannot be read ({type(exc).__name__})") from None
        if not isinstance(data, dict):
            raise _ForeignFolderError(f"{name} holds a {type(data).__name__}, not a mapping")
        created, order = _when(data)
        page = folder / PAGE
        row = {
            "created": created,
            "order": order,
            "experiment": _text(data, "experiment", folder.parent.name),
            "href": (page if page.exists() else path).relative_to(root).as_posix(),
            "run_id": folder.name,
        }
        if kind == "run":
            verdict = data.get("verdict", {})
            channels = verdict.get("channels", {}) if isinstance(verdict, dict) else None
            if not isinstance(channels, dict) or not all(isinstance(v, dict) and isinstance(v.get("relative"), (int, float)) for v in channels.values()):
                raise _ForeignFolderError(f"{name} has no verdict of channels")
            text = banner(bool(data.get("equivalent")), bool(verdict.get("motion_equivalent")))
            figures = ", ".join(f"{c} {v['relative']:.1e}" for c, v in channels.items())
            return row | {"kind": "run", "verdict": text["head"], "css": text["css"], "figures": figures}
        return row | {
            "kind": _text(data, "kind", folder.name.split("-", 1)[0]),
            "verdict": _text(data, "headline"),
            "css": _text(data, "css"),
            "figures": _text(data, "figures"),
        }
    return None


def write_index(root: Path) -> Path:
    """``root/index.html``: every result folder under ``root`` (``root/<experiment>/<run-id>``), newest first.

    The results root is shared ground: a folder whose JSON is not what equiv-bench writes (another
    tool's, a corrupt or truncated one) is left out, named in one warning line on stderr, and never
    fails the command that wrote its own result."""
    root = Path(root)
    rows, skipped = [], []
    for folder in sorted(root.glob("*/*")):
        if folder.is_dir() and not folder.name.startswith("."):
            try:
                row = _index_row(folder, root)
            except _ForeignFolderError as exc:
                skipped.append(f"{folder} ({exc})")
                continue
            if row is not None:
                rows.append(row)
    if skipped:
        shown = "; ".join(skipped[:3]) + (f"; and {len(skipped) - 3} more" if len(skipped) > 3 else "")
        print(f"equiv-bench: warning: {root / INDEX} leaves out {len(skipped)} folder{'s' * (len(skipped) > 1)} it cannot read: {shown}", file=sys.stderr)
    rows.sort(key=lambda r: (r["order"], r["created"], r["run_id"]), reverse=True)
    from equiv_bench import __version__

    html = environment().get_template("index.html").render(rows=rows, version=__version__, created=None)
    return write_text(root / INDEX, html)


# ------------------------------------------------------------------ summary pages (sweep, sensitivity, identify, predict)
def cell(value: Any, fmt: str = ".4g") -> dict[str, Any]:
    """A table cell: numbers formatted (``fmt``) and right-aligned, anything else as text."""
    if isinstance(value, bool) or value is None:
        return {"text": "-" if value is None else ("yes" if value else "no"), "num": False}
    if isinstance(value, (int, float)):
        return {"text": format(value, fmt) if isinstance(value, float) else str(value), "num": True}
    return {"text": str(value), "num": False}


def table(
    headers: list[str], rows: Iterable[Iterable[Any]], *, highlight: Iterable[bool] | None = None, fmt: str = ".4g"
) -> dict[str, Any]:
    """A section's table: ``rows`` of values (see :func:`cell`), rows flagged in ``highlight`` shown as differing."""
    flags = list(highlight) if highlight is not None else None
    out = []
    for i, row in enumerate(rows):
        out.append({"cells": [cell(v, fmt) for v in row], "highlight": bool(flags[i]) if flags is not None else False})
    return {"headers": headers, "rows": out}


def section(title: str, *, note: str = "", pairs: Iterable[tuple[str, Any]] = (), figures: Iterable[tuple[Path, str]] = (),
            links: Iterable[tuple[str, str]] = (), **tables: Any) -> dict[str, Any]:  # fmt: skip
    """One section of a summary page: key-value pairs, a table (``headers=..., rows=...``), embedded figures, links beside the page."""
    return {
        "title": title,
        "note": note,
        "pairs": [(k, v) for k, v in pairs],
        "headers": tables.get("headers"),
        "rows": tables.get("rows", []),
        "figures": [{"src": data_uri(path), "caption": caption} for path, caption in figures if Path(path).is_file()],
        "links": [{"href": href, "text": text} for href, text in links],
    }


def summary_page(title: str, subtitle: str, head: str, css: str, lines: Iterable[str], sections: Iterable[dict[str, Any]]) -> str:
    """A self-contained page of a sweep, a sensitivity study, an identification or a prediction."""
    from equiv_bench import __version__

    return (
        environment()
        .get_template("summary.html")
        .render(
            title=title,
            subtitle=subtitle,
            banner={"head": head, "css": css, "lines": list(lines)},
            sections=list(sections),
            version=__version__,
            created=None,
        )
    )


def write_summary(folder: Path, page: str, *, kind: str, experiment: str, headline: str, css: str = "", figures: str = "") -> Path:
    """Write a summary folder's ``report.html`` and the ``page.json`` the index lists it by."""
    import time

    write_text(folder / PAGE, page)
    descriptor = {"kind": kind, "experiment": experiment, "headline": headline, "css": css, "figures": figures,
                  "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "created_unix": time.time()}  # fmt: skip
    return write_text(folder / DESCRIPTOR, json_text(descriptor))
