"""``run``: simulate both systems of an experiment, compare, decide, write the run folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from equiv_bench.commands.render import add_video_options, video_options, video_options_given
from equiv_bench.errors import InputError
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import RunResult, prepare, run
from equiv_bench.experiment.verdict import CHANNEL_LABELS
from equiv_bench.files import check_output_dir, json_line
from equiv_bench.output.report import write_run


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run an experiment: both systems in MuJoCo, nondimensional comparison, verdict")
    p.add_argument("experiment", type=Path, help="an experiment file (YAML)")
    p.add_argument("--results", type=Path, default=Path("results"), help="results root (default: ./results)")
    p.add_argument("--check", action="store_true", help="exit 1 unless the verdict matches the file's expect_equivalent")
    p.add_argument("--json", action="store_true", help="print the report summary as JSON")
    p.add_argument("--csv", action="store_true", help="also write one CSV per system (as output.csv: true)")
    p.add_argument("--video", action="store_true", help="also render video.mp4 and key frames into the run folder (as output.video: true)")
    add_video_options(p)
    p.set_defaults(func=cmd_run)


def summary(result: RunResult, folder: Path) -> list[str]:
    exp = result.prepared.experiment
    s1, s2 = (result.prepared.sides[k] for k in ("system1", "system2"))
    verdict = result.verdict
    lines = [f"{exp.name}: {s1.name} vs {s2.name}: {verdict.text}"]
    for c, v in verdict.channels.items():
        mark = "ok  " if v.passed else "FAIL"
        lines.append(f"  {mark} {CHANNEL_LABELS[c]:<17} max {v.absolute:.3e} nondimensional, {v.relative:.2e} of its scale {v.scale:.3g} (tolerance {v.tolerance:g})")
    lines.append(f"  time scale (1/2) {1 / result.prepared.scales.time:.6g}, torque scale (1/2) {1 / result.prepared.scales.torque:.6g}")
    lines += [f"  report: {folder / 'report.html'} ({folder / 'report.json'})", f"  written: {written_summary(folder)}"]
    return lines


def written_summary(folder: Path) -> str:
    """What the run folder holds, e.g. ``report.json, trajectories.npz, 4 PNG images, 2 MJCF models (2.2 MB)``."""
    files = [p for p in sorted(folder.iterdir()) if p.is_file()]
    kinds = {".png": "PNG images", ".xml": "MJCF models", ".csv": "CSV files"}
    names = [p.name for p in files if p.suffix not in kinds]
    names += [f"{n} {kinds[s]}" for s in kinds if (n := sum(p.suffix == s for p in files))]
    return f"{', '.join(names)} ({sum(p.stat().st_size for p in files) / 1e6:.2g} MB)"


def cmd_run(args: argparse.Namespace) -> int:
    exp = load_experiment(args.experiment)
    check_output_dir(args.results / exp.name, what="results folder (--results)")  # an unusable results folder fails before the simulation
    options = video_options(args) if args.video or exp.output.video else None
    if options is None and (given := video_options_given(args)):
        flag, value = given[0]
        raise InputError("<argument>", flag, value, "--video with it (the video options shape the video that --video renders)")
    prepared = prepare(exp)
    if options is not None:
        import mujoco

        from equiv_bench.output.video import check_magnify, select_backend

        options.check()
        check_magnify([mujoco.MjModel.from_xml_string(s.xml) for s in prepared.sides.values()], options)
        select_backend()  # no OpenGL: fail before simulating
    result = run(exp, progress=not args.no_progress, prepared=prepared)
    folder = write_run(result, args.results, csv=args.csv or None)
    video = None
    if options is not None:
        import mujoco

        from equiv_bench.output.video import RenderUnavailableError, describe, render_result

        try:
            video = render_result(result, folder, options)
        except (RuntimeError, OSError, ValueError, mujoco.FatalError) as exc:  # GL, ffmpeg, disk: the run itself is complete and kept
            print("\n".join(summary(result, folder)))
            raise RenderUnavailableError(f"rendering failed ({type(exc).__name__}: {exc}); the run is kept in {folder}") from None
    from equiv_bench.distortion.run_correction import correction_lines, run_correction  # a distorted pair: the first-order correction

    correction = run_correction(result)
    if args.json:
        out = {
            "distortion_correction": correction,
            "equivalent": result.equivalent,
            "verdict": result.verdict.text,
            "run_dir": str(folder),
            "max_q_error": result.comparison.max_error("q"),
            "channels": {c: {"max_abs": v.absolute, "relative": v.relative, "passed": v.passed} for c, v in result.verdict.channels.items()},
        }
        print(json_line(out | ({"video": str(video.video)} if video else {})))
    else:
        print("\n".join(summary(result, folder)))
        if correction is not None:
            print("\n".join(correction_lines(correction)))
        if video is not None:
            print("\n".join(describe(video)))
    if args.check and result.verdict.meets(exp.expect_equivalent) is False:
        got = "equivalent" if result.equivalent else "motion only" if result.verdict.motion_equivalent else "not equivalent"
        print(f"equiv-bench: check failed: expected equivalent={exp.expect_equivalent}, got {got}")
        return 1
    return 0
