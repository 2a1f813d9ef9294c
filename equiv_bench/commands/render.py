"""``render``: the video (and PNG key frames) of a run folder: system 2 as a ghost over system 1,
or the two side by side, at one nondimensional scale."""

from __future__ import annotations

import argparse
from pathlib import Path

from equiv_bench.output.frames import LAYOUTS
from equiv_bench.output.video_options import VideoOptions

_DEFAULTS = VideoOptions()


def magnification(text: str) -> float | None:
    """``--magnify``: ``auto`` (None) or a number (checked by :meth:`VideoOptions.check`)."""
    if text.strip().lower() == "auto":
        return None
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected auto or a number, got {text!r}") from None


def add_video_options(p: argparse.ArgumentParser) -> None:
    """The options of the video, shared by ``render`` and ``run --video``."""
    p.add_argument(
        "--layout",
        choices=LAYOUTS,
        default=_DEFAULTS.layout,
        help=f"overlay: system 2 as a translucent blue ghost over system 1; side-by-side: the two next to each other (default {_DEFAULTS.layout})",
    )
    p.add_argument(
        "--magnify",
        type=magnification,
        default=_DEFAULTS.magnify,
        metavar="auto|K",
        help="draw the elastic joints' deflection (a flexible link's bending) K times larger in both systems; "
        "auto (default): the largest deflection drawn as about 15%% of the motion's size; 1: as simulated",
    )
    p.add_argument("--fps", type=float, default=_DEFAULTS.fps, help=f"frame rate (default {_DEFAULTS.fps:g})")
    p.add_argument("--width", type=int, default=_DEFAULTS.width, help=f"frame width in pixels, even (default {_DEFAULTS.width})")
    p.add_argument(
        "--height",
        type=int,
        default=_DEFAULTS.height,
        help=f"frame height in pixels, even, caption band included (default {_DEFAULTS.height})",
    )
    p.add_argument(
        "--seconds",
        dest="video_seconds",
        type=float,
        default=_DEFAULTS.seconds,
        help=f"length of the clip, which always shows the whole run (default {_DEFAULTS.seconds:g} s)",
    )
    p.add_argument("--keyframes", type=int, default=_DEFAULTS.keyframes, help=f"PNG key frames to write (default {_DEFAULTS.keyframes})")
    p.add_argument(
        "--min-radius",
        type=float,
        default=_DEFAULTS.min_radius,
        help=f"draw links at least this thick, as a fraction of the camera distance (default {_DEFAULTS.min_radius:g}; 0: as modelled)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


#: The video options (fields of :class:`VideoOptions`) and their flags.
VIDEO_FLAGS: dict[str, str] = {
    "layout": "--layout", "magnify": "--magnify", "fps": "--fps", "width": "--width", "height": "--height",
    "seconds": "--seconds", "keyframes": "--keyframes", "min_radius": "--min-radius",
}  # fmt: skip


def video_options_given(args: argparse.Namespace) -> list[tuple[str, object]]:
    """``(flag, value)`` of every video option set to other than its default (:class:`VideoOptions`' own)."""
    given = video_options(args)
    return [(flag, getattr(given, field)) for field, flag in VIDEO_FLAGS.items() if getattr(given, field) != getattr(_DEFAULTS, field)]


def video_options(args: argparse.Namespace) -> VideoOptions:
    return VideoOptions(
        fps=args.fps,
        width=args.width,
        height=args.height,
        seconds=args.video_seconds,
        keyframes=args.keyframes,
        layout=args.layout,
        magnify=args.magnify,
        min_radius=args.min_radius,
        progress=not args.no_progress,
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render a run folder's video, system 2 as a ghost over system 1 (or side by side) in step in tau, to video.mp4 and key frames")
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder written by 'equiv-bench run'")
    add_video_options(p)
    p.add_argument("--force", action="store_true", help="overwrite an existing video.mp4, video.json and key frames")
    p.set_defaults(func=cmd_render)


def cmd_render(args: argparse.Namespace) -> int:
    from equiv_bench.output.video import describe, render_run

    options = video_options(args)
    options.check()
    result = render_run(args.run_dir, options, force=args.force)
    print("\n".join(describe(result)))
    return 0
