"""What a video is to be: its options, with no rendering machinery imported (the command line's
parsers read their defaults from here; :mod:`equiv_bench.output.video` renders)."""

from __future__ import annotations

from dataclasses import dataclass

from equiv_bench.errors import InputError
from equiv_bench.output.frames import LAYOUTS, Layout
from equiv_bench.output.framing import MAX_MAGNIFICATION

#: The model camera whose orientation and field of view the framing keeps, by default.
CAMERA = "side"


#: Largest frame side in pixels, frame rate and clip length: beyond them a render is a typo, not a video.
MAX_PIXELS = 4096
MAX_FPS = 240.0
MAX_SECONDS = 600.0

@dataclass(frozen=True)
class VideoOptions:
    """What to render. ``width`` x ``height`` is the whole frame, caption band included."""

    fps: float = 30.0
    width: int = 1280
    height: int = 720
    seconds: float = 4.0
    """Length of the clip, which always spans the whole common tau range of the run."""
    keyframes: int = 5
    """PNG stills at evenly spaced frames of the clip (the first and the last included); 0: none."""
    layout: str = "overlay"
    """``overlay`` (system 2 as a ghost over system 1) or ``side-by-side``."""
    magnify: float | None = None
    """Draw the elastic joints' deflection this many times larger; ``None``: automatic."""
    camera: str = CAMERA
    """The model camera whose orientation and field of view the framing keeps."""
    min_radius: float = 0.012
    """Draw links at least this thick (radius over the camera distance; 0: the model's own radii)."""
    shadow_size: int = 1024
    """Largest shadow map (MuJoCo's default 4096 costs about 3x the render time in software GL)."""
    qp: int = 20
    """h264 quantisation parameter (lower: better and larger; mediapy's default is 28 above 640x480)."""
    progress: bool = True

    @property
    def n_frames(self) -> int:
        return max(2, round(self.fps * self.seconds))

    @property
    def frame_layout(self) -> Layout:
        return Layout.of(self.layout, self.width, self.height)

    def check(self) -> None:
        for key in ("width", "height"):
            v = getattr(self, key)
            if not isinstance(v, int) or v < 32 or v % 2 or v > MAX_PIXELS:
                raise InputError(
                    "<argument>", f"--{key}", v,
                    f"an even number of pixels from 32 to {MAX_PIXELS} (h264 with yuv420p needs even sizes; "
                    "an offscreen buffer larger than that is not what an OpenGL driver gives)",
                )  # fmt: skip
        if self.layout not in LAYOUTS:
            raise InputError("<argument>", "--layout", self.layout, f"one of {', '.join(LAYOUTS)}")
        band = self.frame_layout.caption
        if self.height < band + 16:
            raise InputError("<argument>", "--height", self.height, f"at least {band + 16} pixels (a {band}-pixel caption band and the view)")
        if not 0 < self.fps <= MAX_FPS:
            raise InputError("<argument>", "--fps", self.fps, f"a frame rate above 0 and at most {MAX_FPS:g}")
        if not 0 < self.seconds <= MAX_SECONDS:
            raise InputError("<argument>", "--seconds", self.seconds, f"a clip length above 0 and at most {MAX_SECONDS:g} s")
        if self.magnify is not None and not 1 <= self.magnify <= MAX_MAGNIFICATION:
            raise InputError("<argument>", "--magnify", self.magnify, f"auto, or a factor from 1 (as simulated) to {MAX_MAGNIFICATION:g}")
        if not 0 <= self.min_radius < 0.1:
            raise InputError("<argument>", "--min-radius", self.min_radius, "a fraction of the camera distance from 0 to 0.1")
        if not 0 <= self.keyframes <= self.n_frames:
            raise InputError("<argument>", "--keyframes", self.keyframes, f"0 to {self.n_frames} (the clip's frame count)")


