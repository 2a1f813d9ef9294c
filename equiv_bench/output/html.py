"""Self-contained HTML pages that people read: one per run, and ``results/index.html``.

A page opens from disk with no network: the CSS is inline and the plots are embedded (PNG as
``data:`` URIs); the video, when there is one, is linked beside the page by a relative path, so a
copied run folder still works on another machine. Templates are jinja2 files in
``equiv_bench/output/templates`` (autoescaped; shared blocks in ``macros.html``). The page
holds the outcome banner (the result against the experiment's expectation,
:mod:`equiv_bench.output.outcome`, with the physics verdict and the reason beside it,
:mod:`equiv_bench.output.reason`), the compared strip (:mod:`equiv_bench.output.strip`), every
channel against its tolerance with its margin, the plots in the order they decide (with the
paper's figure numbers in their captions where the experiment declares them), the video's
key-frame strip, the experiment's settings, both systems' parameters (SI prefixes, the ratio
against the scale factor, the parameter that broke the equivalence highlighted), the pi groups
side by side with those that differ highlighted (or, for MJCF arms, the model fields that break
the scale), the scale factors and the files of the run with their true sizes. Numbers are
written by :mod:`equiv_bench.output.numbers`.
"""

from __future__ import annotations

import base64
import json
import math
import re
import sys
from collections.abc import Iterable, Mapping
from fractions import Fraction
from functools import cache
from pathlib import Path
from typing import Any

import jinja2

from equiv_bench.experiment.verdict import percent_or_e
from equiv_bench.files import json_text, write_text
from equiv_bench.output import outcome, strip
from equiv_bench.output.numbers import margin, percent, readable_quantity, si, sig
from equiv_bench.output.reason import reasons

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
    """The physics verdict alone (the page's banner leads with the outcome, :mod:`equiv_bench.output.outcome`)."""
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


def plain(value: Any) -> str:
    """A setting as people read it, not JSON: ``setpoint: start 0, 0; goal pi/2, -pi/2``."""
    if isinstance(value, dict):
        return "; ".join(f"{k} {plain(v)}" if not isinstance(v, dict) else f"{k}: {plain(v)}" for k, v in value.items()) or "-"
    if isinstance(value, (list, tuple)):
        return ", ".join(plain(v) for v in value)
    if isinstance(value, float):
        return sig(value, 6)
    return str(value)


def _settings(report: Mapping[str, Any]) -> list[tuple[str, str]]:
    s = _compact(report["settings"])
    rows = [
        ("controller", controller_text(report)),
        ("reference", plain(s["reference"])),
        ("duration", plain(s["duration"])),
        ("tolerance", ", ".join(f"{k} {percent_or_e(v)}" for k, v in report["tolerance"].items())),
    ]
    for label in ("system1", "system2"):
        side = report["systems"][label]
        gains = ", ".join(
            f"{k} = {', '.join(sig(x, 4) for x in v)} {readable_quantity('1 ' + side['gain_units'][k], always=True).partition(' ')[2]}".rstrip()
            for k, v in side["gains"].items()
        )
        rows.append((f"{label}: gains", gains or "none"))
        rows.append(
            (
                f"{label}: step, hold, steps",
                f"{si(side['timestep_s'], 's')}, {side['sample_steps']} step(s), {side['steps']} steps ({side['loop']}, {side['integrator']})",
            )
        )
    return rows


def controller_text(report: Mapping[str, Any]) -> str:
    ctrl = report["controller"]
    return f"{ctrl['kind']}, designed on {ctrl['designed_on']}" + (", with compensation (Eq. 25)" if ctrl["compensation"] else "")


#: A number written with more digits than a reader can use (a designed system's values are
#: computed, e.g. 0.20457818181818188): shown to 10 significant digits (report.json keeps them all).
_LONG_NUMBER = re.compile(r"(?<![\w.])[-+]?\d*\.\d{11,}(?:[eE][-+]?\d+)?")


def _readable(text: str) -> str:
    return _LONG_NUMBER.sub(lambda m: format(float(m.group(0)), ".10g"), text)


def _expected_ratio(report: Mapping[str, Any], group: Mapping[str, Any]) -> float | None:
    """The scale factor of a parameter's dimension, system 2 over system 1, from its pi group's exponents."""
    base = report["scale_factors"].get("base_ratios") or {}
    exps = group.get("exponents")
    if not base or not exps or len(exps) != len(base):
        return None
    out = 1.0
    for ratio, e in zip(base.values(), exps, strict=True):
        out *= float(ratio) ** float(Fraction(e))
    return out


def _parameters(report: Mapping[str, Any], moved: set[str]) -> list[dict[str, Any]]:
    s1, s2 = report["systems"]["system1"], report["systems"]["system2"]
    if s1.get("parameters_as_written") is not None:
        p1, p2 = s1["parameters_as_written"], s2["parameters_as_written"]
        groups = {g.get("parameter"): g for g in (report.get("pi_groups") or {}).get("system1", [])}
        rows = []
        for n in dict.fromkeys([*p1, *p2]):
            a, b = p1.get(n), p2.get(n)
            ratio = expected = ""
            va, vb = _number(a), _number(b)
            if va and vb is not None:
                ratio = sig(vb / va, 4)
                exp = _expected_ratio(report, groups[n]) if n in groups else None
                expected = sig(exp, 4) if exp is not None else ""
            rows.append({"name": n, "system1": readable_quantity(a) if a else "-", "system2": readable_quantity(b) if b else "-",
                         "ratio": ratio, "expected": expected, "differs": n in moved})  # fmt: skip
        return rows
    blank = {"ratio": "", "expected": "", "differs": False}
    rows = [{"name": "controlled joints", "system1": ", ".join(s1["joints"]), "system2": ", ".join(s2["joints"])} | blank]
    rows.append({"name": "actuation", "system1": s1["actuation"], "system2": s2["actuation"]} | blank)
    rows.append({"name": "as-built errors", "system1": plain(s1["model_errors"] or "none"), "system2": plain(s2["model_errors"] or "none"),
                 **blank} | {"differs": bool(s1["model_errors"] or s2["model_errors"])})  # fmt: skip
    g1, g2 = s1["gravity"], s2["gravity"]
    rows.append({"name": "gravity", "system1": f"{sig(g1, 4)} m/s²", "system2": f"{sig(g2, 4)} m/s²", "ratio": sig(g2 / g1, 4) if g1 else "",
                 "expected": "", "differs": False})  # fmt: skip
    return rows


def _number(text: str | None) -> float | None:
    try:
        return float(str(text).split()[0]) if text else None
    except ValueError:
        return None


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
                "value1": sig(g["value"], 6),
                "value2": sig(other["value"], 6),
                "differs": rel is not None,
                "difference": percent(rel) if rel is not None else "",
            }
        )
    return rows


#: The run page's plots in the order they decide: the error against the tolerance, the difference per joint, then the overlays.
PLOT_ORDER = ("error", "difference", "angles", "torques", "torques_dimensional", "compensation", "tip_deflection", "tip_position")


def _plot_rank(p: Mapping[str, Any]) -> int:
    stem = Path(p["file"]).stem
    return PLOT_ORDER.index(stem) if stem in PLOT_ORDER else len(PLOT_ORDER)


def run_strip(report: Mapping[str, Any], run_id: str, *, links: Iterable[tuple[str, str]] = ()) -> dict[str, Any]:
    """The compared strip of a run's page (:func:`equiv_bench.output.strip.compared`)."""
    systems = {label: {"name": report["systems"][label]["name"], "gravity": report["systems"][label]["gravity"]} for label in ("system1", "system2")}
    role_of = strip.roles({k: v["gravity"] for k, v in systems.items()})
    return strip.compared(
        systems,
        scales=strip.scale_pairs(report["scale_factors"], role_of),
        controller=controller_text(report),
        run_id=run_id,
        command=report.get("command", ""),
        versions=report.get("versions", {}),
        links=links,
    )


def _files(folder: Path, sizes: Mapping[str, int]) -> list[tuple[str, str]]:
    names = {p.name: p.stat().st_size for p in folder.iterdir() if p.is_file() and not p.name.startswith(".")} | dict(sizes)
    return sorted((name, human_size(n)) for name, n in names.items())


def run_page(report: Mapping[str, Any], folder: Path, sizes: Mapping[str, int] | None = None) -> str:
    """The HTML of a run folder's page, from its ``report.json`` data and the files beside it
    (``sizes``: the sizes of files about to be written, e.g. this page's own)."""
    verdict = report["verdict"]
    judged = [
        c | {"relative_text": percent_or_e(c["relative"]), "tolerance_text": percent_or_e(c["tolerance"]), "margin": margin(c["relative"], c["tolerance"]),
             "max_abs_text": sig(c["max_abs"], 3), "scale_text": sig(c["scale"], 3)}
        for c in verdict["channels"].values()
    ]  # fmt: skip
    labels = {"tip": "tip position (over the reference length)", "command": "controller command"}
    other = [
        {"quantity": labels.get(c, c), "max_abs": sig(e["max_abs"], 3), "scale": sig(e["scale"], 3), "relative": percent_or_e(e["relative"])}
        for c, e in report["errors"].items()
        if c not in verdict["channels"]
    ]
    plots = [
        {"src": data_uri(folder / p["file"]), "caption": p["caption"][0].upper() + p["caption"][1:], "paper_figure": p.get("paper_figure")}
        for p in sorted(report.get("plots", []), key=_plot_rank)
        if (folder / p["file"]).is_file()
    ]
    video = folder / "video.mp4"
    info = json.loads((folder / "video.json").read_text()) if (folder / "video.json").is_file() else {}
    sc = report["scale_factors"]
    settings = report["settings"]
    found = reasons(report)
    out = outcome.of_report(dict(report))
    run_id = report.get("run_id") or folder.name
    return (
        environment()
        .get_template("run.html")
        .render(
            exp={"name": report["experiment"], "description": settings.get("description", "")},
            source=Path(report["source"]).name,
            verdict=verdict,
            outcome=out,
            # the reason beside a failing verdict only: an equivalent run's parameter differences did not break it
            reasons=([r["text"] for r in found] or list(verdict.get("causes", []))) if not verdict.get("equivalent") else [],
            compared=run_strip(report, run_id, links=[("../../index.html", "all results (index)")]),
            channels=judged,
            other_channels=other,
            plots=plots,
            video=video.name if video.exists() else None,
            video_notes=_video_notes(info),
            keyframes=_keyframes(info, folder),
            settings=_settings(report),
            names={label: report["systems"][label]["name"] for label in ("system1", "system2")},
            parameters=_parameters(report, {r["parameter"] for r in found if r.get("parameter")}),
            pi_groups=_pi_groups(report),
            fields=[
                {"label": f"{m['element']} {m['field'].split('_', 1)[1]}[{m['index']}]", "change": percent(m["relative_difference"]),
                 "expected_text": sig(m["expected"], 6), "actual_text": sig(m["actual"], 6)}
                for m in report.get("differing_model_fields", [])
            ],
            scales=[(k, sig(sc["system2_over_system1"][k], 6), sig(sc["system1_over_system2"][k], 6)) for k in sc["system2_over_system1"]],
            files=_files(folder, sizes or {}),
            version=report["versions"].get("equiv-bench", ""),
            created=report["created"],
        )
    )


def _keyframes(info: Mapping[str, Any], folder: Path) -> list[dict[str, Any]]:
    """The key-frame strip: the stills in order of tau, the worst frame (with its difference inset) among them."""
    listed = [k for k in info.get("keyframe_info", []) if (folder / k.get("file", "")).is_file()]
    if not listed:
        return [{"href": p.name, "worst": False, "caption": p.name} for p in sorted(folder.glob("keyframe_*.png"))]
    return [
        {"href": k["file"], "worst": bool(k.get("worst")),
         "caption": ("worst frame, with the difference inset: " if k.get("worst") else "")
         + f"τ = {sig(k['tau'], 3)}, {sig(100 * k['arm_pixels_one_system_only'], 3)}% of the arms' pixels one system only"}
        for k in listed
    ]  # fmt: skip


def _video_notes(info: Mapping[str, Any]) -> list[str]:
    """What the video's ``video.json`` says a reader should know: the layout, the magnification, how far the two systems' pictures differ."""
    if not info:
        return []
    notes = []
    if info.get("layout"):
        colours = info.get("colours") or {}
        words = (
            f" (system 2 a {colours.get('system2', 'blue')} ghost over system 1 in {colours.get('system1', 'amber')}: grey where they coincide)"
            if info["layout"] == "overlay"
            else ""
        )
        notes.append(f"Layout: {info['layout']}{words}")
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


def write_page_and_report(folder: Path, report: dict[str, Any]) -> Path:
    """Write ``report.html`` and ``report.json`` with true sizes: the page's Files table and
    ``report.json``'s ``written`` (every other file of the folder, video and key frames included)
    give each file's size as written, the page's own and report.json's included (a fixed point:
    the sizes are written until they no longer change)."""
    sizes: dict[str, int] = {}
    for _ in range(6):
        page = run_page(report, folder, sizes)
        page_bytes = len(page.encode())
        report["written"] = {n: b for n, b in written_on_disk(folder).items() if n not in (PAGE, "report.json")} | {PAGE: page_bytes}
        text = json_text(report)
        new = {PAGE: page_bytes, "report.json": len(text.encode())}
        if new == sizes:
            break
        sizes = new
    write_text(folder / PAGE, page)
    write_text(folder / "report.json", text)
    return folder / PAGE


def written_on_disk(folder: Path) -> dict[str, int]:
    """``name -> bytes`` of every file in a folder (hidden ones aside)."""
    return {p.name: p.stat().st_size for p in sorted(folder.iterdir()) if p.is_file() and not p.name.startswith(".")}


def write_run_page(folder: Path) -> Path:
    """(Re)write ``folder/report.html`` and ``report.json``'s ``written`` from the folder's files (after a render, too)."""
    report = json.loads((folder / "report.json").read_text())
    return write_page_and_report(folder, report)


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
            tols = {c: v.get("tolerance") for c, v in channels.items()}
            figures = ", ".join(
                f"{c} {percent_or_e(v['relative'])}" + (f" ({margin(v['relative'], t)})" if isinstance(t, (int, float)) and t > 0 else "")
                for (c, v), t in zip(channels.items(), tols.values(), strict=True)
            )
            out = outcome.outcome(bool(data.get("equivalent")), bool(verdict.get("motion_equivalent")), data.get("expect_equivalent"))
            return row | {"kind": "run", "verdict": text["head"], "css": text["css"], "figures": figures,
                          "outcome": out.outcome, "outcome_css": out.css}  # fmt: skip
        css = _text(data, "css")
        return row | {
            "kind": _text(data, "kind", folder.name.split("-", 1)[0]),
            "verdict": _text(data, "headline"),
            "css": css,
            "figures": _text(data, "figures"),
            "outcome": _text(data, "outcome", "-"),
            "outcome_css": _text(data, "outcome_css", "neutral"),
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


def summary_page(
    title: str,
    subtitle: str,
    head: str,
    css: str,
    lines: Iterable[str],
    sections: Iterable[dict[str, Any]],
    *,
    badges: Iterable[outcome.Badge] = (),
    compared: dict[str, Any] | None = None,
) -> str:
    """A self-contained page of a sweep, a sensitivity study, an identification or a prediction
    (``badges``: separate findings shown side by side instead of one banner; ``compared``: the
    strip of :func:`equiv_bench.output.strip.compared`)."""
    from equiv_bench import __version__

    return (
        environment()
        .get_template("summary.html")
        .render(
            title=title,
            subtitle=subtitle,
            banner={"head": head, "css": css, "lines": list(lines), "badges": [b.to_dict() for b in badges]},
            compared=compared,
            sections=list(sections),
            version=__version__,
            created=None,
        )
    )


def write_summary(folder: Path, page: str, *, kind: str, experiment: str, headline: str, css: str = "", figures: str = "",
                  outcome: str = "-", outcome_css: str = "neutral") -> Path:  # fmt: skip
    """Write a summary folder's ``report.html`` and the ``page.json`` the index lists it by
    (``outcome``: what the index's outcome column says, e.g. a prediction's bound held)."""
    import time

    write_text(folder / PAGE, page)
    descriptor = {"kind": kind, "experiment": experiment, "headline": headline, "css": css, "figures": figures,
                  "outcome": outcome, "outcome_css": outcome_css,
                  "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "created_unix": time.time()}  # fmt: skip
    return write_text(folder / DESCRIPTOR, json_text(descriptor))
