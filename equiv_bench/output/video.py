"""Offscreen videos of a run: both systems side by side, in step in nondimensional time.

Each half is the system's own model (``system1.xml`` / ``system2.xml`` of the run folder),
posed with its own logged ``qpos`` and seen through its own camera ``side``, which the model
generators place at a distance proportional to the system's length scale. Frames are taken at
one common grid of nondimensional time ``tau = Omega t``, so two equivalent systems give two
identical halves; nothing is rescaled from one system into the other. A caption band at the
top of each half gives the system's name, its gravity and its own real time ``t = tau / Omega``.

Rendering is headless: the OpenGL backend is ``MUJOCO_GL`` when it is set, else the first of
``egl`` and ``osmesa`` that can create a context (tried in a subprocess, because a failed
PyOpenGL platform cannot be undone in-process). ``import mujoco`` binds
``mujoco.Renderer`` to the backend ``MUJOCO_GL`` named *at import time* (glfw when it was
unset), so this module does not use ``mujoco.Renderer``: it creates the chosen backend's
``GLContext`` itself and renders with ``mjr_render``. The clip is encoded by mediapy (h264,
yuv420p) with the ffmpeg binary that imageio-ffmpeg ships.
"""

from __future__ import annotations

import copy
import importlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from equiv_bench.errors import EquivBenchError, InputError, OutputExistsError
from equiv_bench.files import output_error

LABELS = ("system1", "system2")
VIDEO_NAME = "video.mp4"
KEYFRAME_PATTERN = "keyframe_{:03d}.png"
CAMERA = "side"

#: What to install when a backend cannot create a context (Debian package names).
INSTALL_HINTS = {
    "egl": "the Debian packages libegl1 and libgl1-mesa-dri (EGL with Mesa's software renderer)",
    "osmesa": "the Debian package libosmesa6",
    "glfw": "a display (X11 or Wayland) and the glfw Python package; on a headless machine use MUJOCO_GL=egl",
}
_BACKEND_MODULES = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa", "glfw": "mujoco.glfw", "glx": "mujoco.glfw"}
_PROBE = "from {module} import GLContext; c = GLContext(16, 16); c.make_current(); c.free()"


class RenderUnavailableError(EquivBenchError, RuntimeError):
    """No OpenGL context can be created for offscreen rendering."""


# ------------------------------------------------------------------ GL backend
def _short(text: str, limit: int = 110) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: text.rfind(" ", 0, limit)] + " ..."


def _probe(name: str) -> str | None:
    """``None`` if backend ``name`` can create a context in a fresh process, else why not (one line)."""
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": name}
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE.format(module=_BACKEND_MODULES[name])],
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return _short(f"{type(exc).__name__}: {exc}")
    if proc.returncode == 0:
        return None
    lines = [ln.strip() for ln in proc.stderr.splitlines() if ln.strip()]
    return _short(lines[-1] if lines else f"exit status {proc.returncode}")


def _context_class(name: str) -> type:
    """Import backend ``name``'s ``GLContext`` class into this process and create one context."""
    os.environ["MUJOCO_GL"] = name
    module = importlib.import_module(_BACKEND_MODULES[name])
    cls = module.GLContext
    with warnings.catch_warnings():  # GLFW warns once per failed call; the error raised says it all
        warnings.simplefilter("ignore")
        ctx = cls(16, 16)
    ctx.make_current()
    ctx.free()
    return cls


def _unavailable(failures: dict[str, str]) -> RenderUnavailableError:
    tried = "; ".join(f"MUJOCO_GL={k}: {v}" for k, v in failures.items())
    hints = " or ".join(f"{INSTALL_HINTS.get(k, 'a working OpenGL')} (for {k})" for k in failures)
    return RenderUnavailableError(
        f"no OpenGL context for offscreen rendering ({tried}); install {hints}, or set MUJOCO_GL to a working backend"
    )


@cache
def select_backend() -> tuple[str, type]:
    """``(name, GLContext class)`` of the OpenGL backend to render with, chosen once per process.

    An existing ``MUJOCO_GL`` is respected (and only it is tried); otherwise ``egl`` then
    ``osmesa``. Raises :class:`RenderUnavailableError` with what to install when none works.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested:
        if requested not in _BACKEND_MODULES:
            raise RenderUnavailableError(f"MUJOCO_GL={requested!r} cannot render offscreen here; use one of egl, osmesa, glfw")
        if requested in ("glfw", "glx") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RenderUnavailableError(
                f"MUJOCO_GL={requested} needs a display, and there is none; use MUJOCO_GL=egl (Debian: libegl1 libgl1-mesa-dri)"
            )
        try:
            return requested, _context_class(requested)
        except Exception as exc:
            raise _unavailable({requested: _short(f"{type(exc).__name__}: {exc}")}) from None
    # PyOpenGL fixes its platform at first import: when something already chose one, only it can work.
    platform = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    candidates = [platform] if "OpenGL" in sys.modules and platform in ("egl", "osmesa") else ["egl", "osmesa"]
    failures: dict[str, str] = {}
    for name in candidates:
        why = _probe(name)
        if why is None:
            try:
                return name, _context_class(name)
            except Exception as exc:
                why = _short(f"{type(exc).__name__}: {exc}")
        failures[name] = why
    raise _unavailable(failures)


# ------------------------------------------------------------------ options
@dataclass(frozen=True)
class VideoOptions:
    """What to render. ``width`` x ``height`` is each half's view; the caption band goes on top."""

    fps: float = 30.0
    width: int = 640
    height: int = 480
    seconds: float = 4.0
    """Length of the clip, which always spans the whole common tau range of the run."""
    keyframes: int = 5
    """PNG stills at evenly spaced frames of the clip (the first and the last included); 0: none."""
    camera: str = CAMERA
    min_radius: float = 0.005
    """Draw links at least this thick (radius over the camera distance; 0: the model's own radii)."""
    shadow_size: int = 1024
    """Largest shadow map (MuJoCo's default 4096 costs about 3x the render time in software GL)."""
    qp: int = 20
    """h264 quantisation parameter (lower: better and larger; mediapy's default is 28 above 640x480)."""
    progress: bool = True

    @property
    def n_frames(self) -> int:
        return max(2, round(self.fps * self.seconds))

    def check(self) -> None:
        for key in ("width", "height"):
            v = getattr(self, key)
            if not isinstance(v, int) or v < 16 or v % 2:
                raise InputError("<argument>", f"--{key}", v, "an even number of pixels >= 16 (h264 with yuv420p needs even sizes)")
        if not self.fps > 0:
            raise InputError("<argument>", "--fps", self.fps, "a positive frame rate")
        if not self.seconds > 0:
            raise InputError("<argument>", "--seconds", self.seconds, "a positive clip length in seconds")
        if not 0 <= self.min_radius < 0.1:
            raise InputError("<argument>", "--min-radius", self.min_radius, "a fraction of the camera distance from 0 to 0.1")
        if not 0 <= self.keyframes <= self.n_frames:
            raise InputError("<argument>", "--keyframes", self.keyframes, f"0 to {self.n_frames} (the clip's frame count)")


# ------------------------------------------------------------------ rendering one view
_ROUND_GEOMS = [int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CYLINDER), int(mujoco.mjtGeom.mjGEOM_CAPSULE)]


def radius_scale(model: mujoco.MjModel, cam_id: int, min_radius: float) -> float:
    """Factor (>= 1) on the radii of the round visual geoms so the thinnest cylinder or capsule is
    at least ``min_radius`` times the camera's distance from the model's centre.

    The camera distance and the radii both scale with the system's length, so two equivalent
    systems get the same factor and still look identical; ``min_radius = 0`` draws the model's
    own radii. Only drawing is affected: the run was simulated (and is posed here) with the model
    as written, whose visual geoms carry no mass.
    """
    cyl = np.isin(model.geom_type, _ROUND_GEOMS[1:])
    if min_radius <= 0 or not cyl.any():
        return 1.0
    distance = float(np.linalg.norm(model.cam_pos[cam_id] - model.stat.center))
    return max(1.0, min_radius * distance / float(model.geom_size[cyl, 0].min()))


class _View:
    """One model seen through one fixed camera, rendered offscreen into its own GL context."""

    def __init__(self, model: mujoco.MjModel, options: VideoOptions, gl_class: type) -> None:
        self.ctx: mujoco.MjrContext | None = None
        width, height, camera = options.width, options.height, options.camera
        model = copy.copy(model)  # the drawing settings below are this view's own
        self.model = model
        self.data = mujoco.MjData(model)
        cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cam_id < 0:
            raise InputError(None, "camera", camera, f"a camera of the model {model_label(model)}")
        scale = radius_scale(model, cam_id, options.min_radius)
        round_geoms = np.isin(model.geom_type, _ROUND_GEOMS)
        model.geom_size[round_geoms, 0] *= scale
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        model.vis.quality.shadowsize = min(model.vis.quality.shadowsize, options.shadow_size)
        self.gl = gl_class(width, height)
        self.gl.make_current()
        self.ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.ctx)
        self.scene = mujoco.MjvScene(model, maxgeom=max(1000, 4 * model.ngeom))
        self.option = mujoco.MjvOption()
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self.camera.fixedcamid = cam_id
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.rgb = np.empty((height, width, 3), dtype=np.uint8)

    def render(self, qpos: np.ndarray) -> np.ndarray:
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)
        self.gl.make_current()
        mujoco.mjv_updateScene(self.model, self.data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self.rgb, None, self.rect, self.ctx)
        return np.flipud(self.rgb).copy()

    def close(self) -> None:
        if self.ctx is not None:
            self.gl.make_current()
            self.ctx.free()
            self.ctx = None
            self.gl.free()


# ------------------------------------------------------------------ what to render
@dataclass
class Track:
    """One system's logged motion and its model."""

    label: str
    model: mujoco.MjModel
    t: np.ndarray  #: (N,) s, the system's own time
    tau: np.ndarray  #: (N,) nondimensional time
    qpos: np.ndarray  #: (N, nq)

    @property
    def name(self) -> str:
        return model_label(self.model)

    @property
    def g(self) -> float:
        return float(np.linalg.norm(self.model.opt.gravity))

    def at(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(t, qpos)`` at the given taus: linear interpolation of the hinge/slide coordinates
        (``nq == nv``); the nearest logged sample when the model has quaternions."""
        t = np.interp(tau, self.tau, self.t)
        if self.model.nq == self.model.nv:
            qpos = np.column_stack([np.interp(tau, self.tau, self.qpos[:, c]) for c in range(self.qpos.shape[1])])
        else:
            idx = np.clip(np.searchsorted(self.tau, tau), 1, len(self.tau) - 1)
            idx -= (tau - self.tau[idx - 1]) < (self.tau[idx] - tau)
            qpos = self.qpos[idx]
        return t, qpos


def model_label(model: mujoco.MjModel) -> str:
    """The system name a generated model carries in its ``<custom>`` text ``equiv_name``."""
    idx = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, "equiv_name")
    if idx >= 0:
        adr, size = model.text_adr[idx], model.text_size[idx]
        return bytes(model.text_data[adr : adr + size - 1]).decode()
    return mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_MODEL, 0) or "model"


def _not_a_run(folder: Path, why: str) -> InputError:
    return InputError(folder, "RUN_DIR", str(folder), f"a run folder written by 'equiv-bench run' ({why})")


def load_tracks(folder: Path) -> list[Track]:
    """Both systems' models and logged motion from a run folder."""
    if not folder.is_dir():
        raise _not_a_run(folder, "no such folder")
    missing = [n for n in ("report.json", "system1.xml", "system2.xml", "trajectories.npz") if not (folder / n).is_file()]
    if missing:
        extra = "; re-run with output: {trajectories: true}" if missing == ["trajectories.npz"] else ""
        raise _not_a_run(folder, f"missing {', '.join(missing)}{extra}")
    tracks = []
    with np.load(folder / "trajectories.npz") as npz:
        for label in LABELS:
            keys = [f"{label}/{k}" for k in ("t", "hat_tau", "qpos")]
            if any(k not in npz.files for k in keys):
                raise _not_a_run(folder, f"trajectories.npz lacks {', '.join(k for k in keys if k not in npz.files)}")
            model = mujoco.MjModel.from_xml_path(str(folder / f"{label}.xml"))
            t, tau, qpos = (np.asarray(npz[k], dtype=float) for k in keys)
            if qpos.ndim != 2 or qpos.shape[1] != model.nq or len(qpos) != len(tau):
                raise _not_a_run(folder, f"{label}/qpos has shape {qpos.shape}, the model has nq = {model.nq}")
            tracks.append(Track(label, model, t, tau, qpos))
    return tracks


def tracks_from_result(result: Any) -> list[Track]:
    """Both systems' models and logged motion from an in-memory :class:`~equiv_bench.experiment.runner.RunResult`."""
    tracks = []
    for label in LABELS:
        traj = result.trajectories[label]
        if traj.qpos is None:
            raise InputError(result.prepared.experiment.source, label, None, "a run that logged qpos")
        model = mujoco.MjModel.from_xml_string(result.prepared.sides[label].xml)
        tracks.append(Track(label, model, traj.t, result.nondimensional[label]["tau"], traj.qpos))
    return tracks


def tau_grid(tracks: list[Track], n_frames: int) -> np.ndarray:
    """``n_frames`` evenly spaced taus over the range both systems were logged on."""
    start = max(float(tr.tau[0]) for tr in tracks)
    end = min(float(tr.tau[-1]) for tr in tracks)
    return np.linspace(start, end, n_frames)


# ------------------------------------------------------------------ composing frames
@dataclass(frozen=True)
class Layout:
    """Where things are in a frame: ``caption`` rows on top, then two views side by side."""

    width: int  #: of one half
    height: int  #: of one view
    caption: int  #: height of the caption band

    @property
    def shape(self) -> tuple[int, int]:
        return self.caption + self.height, 2 * self.width

    def half(self, frame: np.ndarray, i: int) -> np.ndarray:
        """Half ``i`` (0 or 1) of a frame, without its caption band."""
        return frame[self.caption :, i * self.width : (i + 1) * self.width]

    @classmethod
    def of(cls, options: VideoOptions) -> Layout:
        caption = 2 * math.ceil(max(28, 0.12 * options.height) / 2)  # even, for yuv420p
        return cls(options.width, options.height, caption)


@cache
def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        import matplotlib

        return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"), size)
    except (ImportError, OSError):
        return ImageFont.load_default(size)


def _fit_font(draw: Any, lines: list[str], width: int, size: int) -> Any:
    while size > 6 and max(draw.textlength(s, font=_font(size)) for s in lines) > width:
        size -= 1
    return _font(size)


def caption_lines(track: Track, t: float, tau: float) -> list[str]:
    number = track.label.removeprefix("system")
    return [f"system {number}: {track.name}", f"g = {track.g:.4g} m/s²   t = {t:.3f} s   τ = {tau:.3f}"]


def compose(views: list[np.ndarray], captions: list[list[str]], layout: Layout) -> np.ndarray:
    """One frame: the views side by side, each under its own caption band."""
    from PIL import Image, ImageDraw

    band = Image.new("RGB", (layout.shape[1], layout.caption), (24, 24, 28))
    draw = ImageDraw.Draw(band)
    pad = max(4, layout.caption // 7)
    for i, lines in enumerate(captions):
        font = _fit_font(draw, lines, layout.width - 2 * pad, round(0.36 * layout.caption))
        y = pad
        for line in lines:
            draw.text((i * layout.width + pad, y), line, fill=(235, 235, 235), font=font)
            y += round(1.2 * font.size)
    draw.line([(layout.width, 0), (layout.width, layout.caption)], fill=(110, 110, 120), width=2)
    return np.vstack([np.asarray(band), np.hstack(views)])


# ------------------------------------------------------------------ rendering
@dataclass
class RenderResult:
    video: Path
    keyframes: list[Path]
    n_frames: int
    fps: float
    layout: Layout
    backend: str
    tau: np.ndarray
    render_seconds: float  #: posing and rendering both halves, all frames
    total_seconds: float  #: everything, encoding included

    @property
    def ms_per_frame(self) -> float:
        """Posing and rendering both halves of one frame (caption and encoding excluded)."""
        return 1e3 * self.render_seconds / self.n_frames


def _old_outputs(folder: Path, force: bool) -> list[Path]:
    """The video and key frames already in ``folder`` (an error unless ``force``)."""
    old = [p for p in [folder / VIDEO_NAME] if p.exists()] + sorted(folder.glob("keyframe_*.png"))
    if old and not force:
        raise OutputExistsError(f"{old[0]} exists; pass --force to overwrite the video and key frames")
    return old


def render_tracks(tracks: list[Track], folder: Path, options: VideoOptions = VideoOptions(), force: bool = False) -> RenderResult:
    """Render ``video.mp4`` and ``keyframe_*.png`` of two tracks into ``folder``.

    Everything is rendered into a hidden staging folder inside ``folder`` first; the existing
    video and key frames (with ``force``) are replaced only once the new ones are complete, so a
    failed render (no OpenGL, a full disk, Ctrl-C) leaves what was there untouched.
    """
    options.check()
    old = _old_outputs(folder, force)
    backend, gl_class = select_backend()
    import imageio_ffmpeg
    import mediapy
    from tqdm import tqdm

    mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
    layout = Layout.of(options)
    n = options.n_frames
    taus = tau_grid(tracks, n)
    poses = [tr.at(taus) for tr in tracks]
    key_idx = sorted({int(i) for i in np.linspace(0, n - 1, options.keyframes).round()}) if options.keyframes else []
    staged: list[Path] = []
    start = time.perf_counter()
    render_seconds = 0.0
    views: list[_View] = []
    try:
        stage = Path(tempfile.mkdtemp(prefix=".render-", suffix=".partial", dir=folder))
    except OSError as exc:
        raise output_error(folder, exc, "write the video there") from None
    try:
        try:
            with warnings.catch_warnings():  # GLFW warns once per failed call; the error below says it all
                warnings.simplefilter("ignore")
                for tr in tracks:
                    views.append(_View(tr.model, options, gl_class))
        except (mujoco.FatalError, RuntimeError, OSError, AttributeError, ImportError) as exc:  # no usable OpenGL after all
            raise RenderUnavailableError(
                f"cannot render with MUJOCO_GL={os.environ.get('MUJOCO_GL', '<unset>')} ({type(exc).__name__}: {_short(str(exc))}); "
                "set MUJOCO_GL=egl (Debian: libegl1 libgl1-mesa-dri) or osmesa (Debian: libosmesa6)"
            ) from None
        with (
            mediapy.VideoWriter(stage / VIDEO_NAME, shape=layout.shape, fps=options.fps, codec="h264", qp=options.qp) as writer,
            tqdm(total=n, desc=f"render {folder.name}", unit="frame", file=sys.stderr, disable=not options.progress) as bar,
        ):
            for k, tau in enumerate(taus):
                t0 = time.perf_counter()
                images = [view.render(qpos[k]) for view, (_, qpos) in zip(views, poses, strict=True)]
                render_seconds += time.perf_counter() - t0
                captions = [caption_lines(tr, float(t[k]), float(tau)) for tr, (t, _) in zip(tracks, poses, strict=True)]
                frame = compose(images, captions, layout)
                writer.add_image(frame)
                if k in key_idx:
                    path = stage / KEYFRAME_PATTERN.format(len(staged))
                    mediapy.write_image(path, frame)
                    staged.append(path)
                bar.update()
        # Complete: replace the old outputs by the new ones.
        for p in old:
            p.unlink()
        keyframes = [folder / p.name for p in staged]
        for p, final in zip(staged, keyframes, strict=True):
            p.replace(final)
        (stage / VIDEO_NAME).replace(folder / VIDEO_NAME)
    except OSError as exc:
        raise output_error(folder, exc, "write the video") from None
    finally:
        for view in views:
            view.close()
        shutil.rmtree(stage, ignore_errors=True)
    return RenderResult(folder / VIDEO_NAME, keyframes, n, options.fps, layout, backend, taus, render_seconds, time.perf_counter() - start)


def render_run(folder: Path, options: VideoOptions = VideoOptions(), force: bool = False) -> RenderResult:
    """Render a run folder's ``video.mp4`` and key frames from its own models and trajectories;
    the folder's report.html then shows them."""
    folder = Path(folder)
    tracks = load_tracks(folder)
    return _with_page(render_tracks(tracks, folder, options, force), folder)


def render_result(result: Any, folder: Path, options: VideoOptions = VideoOptions(), force: bool = False) -> RenderResult:
    """Render a freshly written run (``equiv-bench run --video``) from the in-memory result."""
    return _with_page(render_tracks(tracks_from_result(result), Path(folder), options, force), Path(folder))


def _with_page(res: RenderResult, folder: Path) -> RenderResult:
    if (folder / "report.json").is_file():
        from equiv_bench.output.html import write_run_page

        write_run_page(folder)
    return res


def describe(res: RenderResult) -> list[str]:
    """Lines the command line prints after rendering."""
    h, w = res.layout.shape
    lines = [
        f"video: {res.video} ({res.n_frames} frames at {res.fps:g} fps = {res.n_frames / res.fps:.2f} s, {w}x{h}, "
        f"tau {res.tau[0]:.3g}..{res.tau[-1]:.3g}; {res.backend}, {res.ms_per_frame:.0f} ms/frame, {res.total_seconds:.1f} s in all)"
    ]
    if res.keyframes:
        lines.append(f"key frames: {', '.join(str(p) for p in res.keyframes)}")
    return lines
