"""The overlay videos' difference figures and render cost for the shipped experiments (issue 16).

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/video_figures.py`` (about five minutes;
``--quick`` for 10-frame 640x360 clips; ``--keep DIR`` to keep the run folders and videos;
``--timing`` for the cost table only).
Each experiment in ``experiments/`` is run as shipped (both systems simulated, each from its own
MJCF) into a temporary results folder and rendered with the default video options (overlay,
1280x720, 4 s at 30 fps). Prints, as Markdown (docs/video.md quotes it), per experiment: the
verdict, the magnification, the difference figures of the render (system 1's and system 2's
views as rendered, lossless, captions excluded: the mean absolute pixel difference and the
share of the arms' pixels covered by only one system, over the clip and in its worst frame),
and the time per frame to pose and render both systems (picture and mask). The load average is
printed before and after: on a busy machine every render slows alike.

``--timing``: the cost of one frame of the rigid arm's negative control, each way of rendering
in turn over interleaved rounds (the minimum over rounds; a busy machine slows all alike): the
former default (two 640x480 pictures, no mask), one 1280x630 view (the overlay's, under a
90-pixel caption band) as a picture, as a segmentation mask, and both systems' picture and mask
with the overlay composite (the default now), and the side-by-side layout's two 640x630 views.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import run
from equiv_bench.output import gl
from equiv_bench.output.frames import overlay
from equiv_bench.output.report import write_run
from equiv_bench.output.video import VideoOptions, load_tracks, plan, render_run

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def timing(root: Path, rounds: int = 7, frames: int = 10) -> None:
    """Print the cost table (see the module docstring)."""
    folder = write_run(run(load_experiment(EXPERIMENTS / "rigid_arm_negative_control.yaml")), root)
    tracks = load_tracks(folder)
    _, gl_class = gl.select_backend()
    cases = {}
    for name, layout, size in [("640x480", "side-by-side", (1280, 480 + 60)), ("1280x720", "overlay", (1280, 720)), ("sbs", "side-by-side", (1280, 720))]:
        opts = VideoOptions(layout=layout, width=size[0], height=size[1], fps=frames, seconds=1, progress=False)
        pl = plan(tracks, opts)
        view_size = (640, 480) if name == "640x480" else opts.frame_layout.view_size
        views = [gl.View(tr.model, view_size, pl.framing.camera(tr.length), pl.framing.fovy, pl.radius_factor, 1024, gl_class) for tr in tracks]
        cases[name] = (views, pl.poses)

    def picture_only(views: list, poses: list) -> None:
        for k in range(frames):
            for v, q in zip(views, poses, strict=True):
                v.render(q[k], mask=False)

    def one_view(views: list, poses: list, mask: bool) -> None:
        for k in range(frames):
            views[0].render(poses[0][k], mask=mask)

    def full(views: list, poses: list, composite: bool) -> None:
        for k in range(frames):
            (a, ma), (b, mb) = (v.render(q[k]) for v, q in zip(views, poses, strict=True))
            if composite:
                overlay(a, b, ma, mb)

    jobs = {
        "former default: two 640x480 pictures, no mask": lambda: picture_only(*cases["640x480"]),
        "one 1280x630 view: picture only": lambda: one_view(*cases["1280x720"], mask=False),
        "one 1280x630 view: picture and mask": lambda: one_view(*cases["1280x720"], mask=True),
        "overlay 1280x720 (default): both systems, pictures, masks, composite": lambda: full(*cases["1280x720"], composite=True),
        "side-by-side 1280x720: two 640x630 views, pictures and masks": lambda: full(*cases["sbs"], composite=False),
    }
    best = dict.fromkeys(jobs, float("inf"))
    for _ in range(rounds):
        for name, job in jobs.items():
            t0 = time.perf_counter()
            job()
            best[name] = min(best[name], (time.perf_counter() - t0) / frames)
    base = best[next(iter(jobs))]
    print("| per frame | ms | over the former default |\n|---|---|---|")
    for name, sec in best.items():
        print(f"| {name} | {1e3 * sec:.0f} | {sec / base:.2f} |")
    for views, _ in cases.values():
        for v in views:
            v.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10-frame 640x360 clips")
    ap.add_argument("--keep", type=Path, help="write the run folders here (default: a temporary folder, removed)")
    ap.add_argument("--layout", default="overlay", choices=("overlay", "side-by-side"))
    ap.add_argument("--timing", action="store_true", help="the cost table only")
    ap.add_argument("names", nargs="*", help="experiment names (default: every experiments/*.yaml)")
    args = ap.parse_args()
    options = VideoOptions(layout=args.layout, progress=False, keyframes=0)
    if args.quick:
        options = VideoOptions(layout=args.layout, progress=False, keyframes=0, fps=10, seconds=1, width=640, height=360)
    if args.timing:
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}\n")
        with tempfile.TemporaryDirectory() as tmp:
            timing(Path(tmp))
        print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        return 0
    files = [EXPERIMENTS / f"{n}.yaml" for n in args.names] or sorted(EXPERIMENTS.glob("*.yaml"))
    h, w = options.frame_layout.shape
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"\n{options.layout}, {w}x{h}, {options.n_frames} frames; figures of the render (views as rendered, captions excluded)\n")
    print("| experiment | verdict | bending | mean abs diff (0-255): clip / worst frame | arm pixels of one system only: clip / worst frame | ms per frame |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        for path in files:
            result = run(load_experiment(path), progress=False)
            folder = write_run(result, root)
            res = render_run(folder, options)
            d = res.difference.summary()
            mag = res.plan.magnification.text() or "-"
            verdict = "equivalent" if result.equivalent else "motion only" if result.verdict.motion_equivalent else "not equivalent"
            print(
                f"| `{path.stem}` | {verdict} | {mag} | {d['mean_abs_diff']:.3g} / {d['worst_frame_mean_abs_diff']:.3g} | "
                f"{100 * d['arm_pixels_one_system_only']:.3g}% / {100 * d['worst_frame_arm_pixels_one_system_only']:.3g}% | "
                f"{res.ms_per_frame:.0f} |",
                flush=True,
            )
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
