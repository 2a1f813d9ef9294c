"""Offscreen videos of a run: system 2 as a ghost over system 1 (or the two side by side), in
step in nondimensional time, at one nondimensional scale.

Each system is its own model (``system1.xml`` / ``system2.xml`` of the run folder) posed with
its own logged ``qpos``. Frames are taken at one common grid of nondimensional time
``tau = Omega t``, and every system is seen through one nondimensional framing
(:mod:`equiv_bench.output.framing`: the camera's position over the system's reference length,
fitted to the motion's extent), so two equivalent systems give two identical pictures; nothing
is rescaled from one system's motion into the other's. The ``overlay`` layout (the default)
lays system 2's moving geometry, tinted and translucent, over system 1's picture
(:mod:`equiv_bench.output.frames`); ``side-by-side`` shows the two pictures next to each other.
A flexible link's bending is drawn ``k`` times larger in both systems. The caption band gives
each system's name, gravity and own real time ``t = tau / Omega``, the common ``tau``, the
layout and ``k``.

The clip is encoded by mediapy (h264, yuv420p) with the ffmpeg binary that imageio-ffmpeg
ships; ``video.json`` beside it records the settings and the difference figures of the two
systems' pictures (:class:`~equiv_bench.output.frames.Difference`).
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from equiv_bench.errors import InputError, OutputExistsError
from equiv_bench.files import json_text, output_error
from equiv_bench.output import framing as fr
from equiv_bench.output.frames import Difference, Layout, Line, compose, difference_map, overlay, with_inset
from equiv_bench.output.gl import INSTALL_HINTS, RenderUnavailableError, View, radius_scale, select_backend
from equiv_bench.output.strip import ROLE_NAMES, ROLE_RGB, roles
from equiv_bench.output.video_options import CAMERA, VideoOptions

__all__ = ["CAMERA", "INSTALL_HINTS", "Layout", "RenderUnavailableError", "VideoOptions", "radius_scale", "select_backend"]


LABELS = ("system1", "system2")
VIDEO_NAME = "video.mp4"
INFO_NAME = "video.json"
KEYFRAME_PATTERN = "keyframe_{:03d}.png"
#: The frame where the two systems' pictures differ most, with the difference inset (beside the key frames).
WORST_NAME = "worst_frame.png"
#: Colour words of the role colours, for captions.
COLOUR_WORDS = {"flight": "amber", "prototype": "blue"}


def track_roles(tracks: Sequence[Track]) -> dict[str, str]:
    """Each track's role (``flight`` or ``prototype``, :func:`equiv_bench.output.strip.roles`)."""
    return roles({tr.label: tr.g for tr in tracks})


def layers(tracks: Sequence[Track]) -> tuple[int, int]:
    """``(solid, ghost)`` indices into ``tracks``: the flight arm is the solid, the prototype its ghost."""
    rl = track_roles(tracks)
    solid = 0 if rl[tracks[0].label] == "flight" else 1
    return solid, 1 - solid


# ------------------------------------------------------------------ what to render
@dataclass
class Track:
    """One system's logged motion, its model and its reference length."""

    label: str
    model: mujoco.MjModel
    t: np.ndarray  #: (N,) s, the system's own time
    tau: np.ndarray  #: (N,) nondimensional time
    qpos: np.ndarray  #: (N, nq)
    length: float  #: m, the reference length that makes the system's positions nondimensional
    title: str = ""  #: the system's name in the run (else the model's own, :func:`model_label`)

    @property
    def name(self) -> str:
        return self.title or model_label(self.model)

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
    lengths, names = _reference_lengths(folder)
    tracks = []
    with np.load(folder / "trajectories.npz") as npz:
        for label in LABELS:
            keys = [f"{label}/{k}" for k in ("t", "hat_tau", "qpos")]
            if any(k not in npz.files for k in keys):
                raise _not_a_run(folder, f"trajectories.npz lacks {', '.join(k for k in keys if k not in npz.files)}")
            model = mujoco.MjModel.from_xml_path(str(folder / f"{label}.xml"))
            fr.film_every_body(model)
            t, tau, qpos = (np.asarray(npz[k], dtype=float) for k in keys)
            if qpos.ndim != 2 or qpos.shape[1] != model.nq or len(qpos) != len(tau):
                raise _not_a_run(folder, f"{label}/qpos has shape {qpos.shape}, the model has nq = {model.nq}")
            tracks.append(Track(label, model, t, tau, qpos, lengths[label], names[label]))
    return tracks


def _reference_lengths(folder: Path) -> tuple[dict[str, float], dict[str, str]]:
    """Each system's reference length (``systems.<label>.references.length_m``) and name from ``report.json``."""
    try:
        systems = json.loads((folder / "report.json").read_text())["systems"]
        lengths = {label: float(systems[label]["references"]["length_m"]) for label in LABELS}
        names = {label: str(systems[label].get("name") or "") for label in LABELS}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise _not_a_run(folder, f"report.json gives no systems.<label>.references.length_m ({type(exc).__name__}: {exc})") from None
    if not all(math.isfinite(v) and v > 0 for v in lengths.values()):
        raise _not_a_run(folder, f"report.json's reference lengths {lengths} are not positive")
    return lengths, names


def tracks_from_result(result: Any) -> list[Track]:
    """Both systems' models and logged motion from an in-memory :class:`~equiv_bench.experiment.runner.RunResult`."""
    tracks = []
    for label in LABELS:
        traj = result.trajectories[label]
        if traj.qpos is None:
            raise InputError(result.prepared.experiment.source, label, None, "a run that logged qpos")
        model = mujoco.MjModel.from_xml_string(result.prepared.sides[label].xml)
        fr.film_every_body(model)
        side = result.prepared.sides[label]
        tracks.append(Track(label, model, traj.t, result.nondimensional[label]["tau"], traj.qpos, side.refs.length, side.name))
    return tracks


def tau_grid(tracks: list[Track], n_frames: int) -> np.ndarray:
    """``n_frames`` evenly spaced taus over the range both systems were logged on."""
    start = max(float(tr.tau[0]) for tr in tracks)
    end = min(float(tr.tau[-1]) for tr in tracks)
    return np.linspace(start, end, n_frames)


# ------------------------------------------------------------------ what the camera shows
@dataclass(frozen=True)
class Magnification:
    """The factor on the elastic joints' deflection, drawn alike in both systems."""

    k: float
    auto: bool
    elastic_joints: int  #: of system 1
    largest_deflection: float  #: the largest deflection of a geom corner in the drawn frames over the reference length, both systems

    def text(self) -> str:
        """Its caption ('' for models without elastic joints)."""
        if not self.elastic_joints:
            return ""
        if self.k == 1:
            return "bending as simulated"
        return f"bending drawn ×{self.k:g}" + (" (auto)" if self.auto else "")


@dataclass
class Plan:
    """Everything decided before the first frame: the taus, each system's times and poses (as
    drawn), the one nondimensional framing, the magnification and the drawn-radius factor."""

    taus: np.ndarray
    times: list[np.ndarray]
    poses: list[np.ndarray]
    framing: fr.Framing
    magnification: Magnification
    radius_factor: float


def check_magnify(models: Sequence[mujoco.MjModel], options: VideoOptions) -> None:
    """Before the work: a magnification other than auto or 1 needs elastic joints to magnify."""
    if options.magnify not in (None, 1) and not any(len(fr.elastic_joints(m)) for m in models):
        raise InputError(
            "<argument>", "--magnify", options.magnify,
            "auto or 1: these models have no elastic joints (hinges or slides with a stiffness and no actuator) to magnify",
        )  # fmt: skip


def plan(tracks: list[Track], options: VideoOptions) -> Plan:
    """Decide the frames' taus, the magnification and the framing (see :mod:`~equiv_bench.output.framing`)."""
    taus = tau_grid(tracks, options.n_frames)
    at = [tr.at(taus) for tr in tracks]
    times, logged = [t for t, _ in at], [q for _, q in at]
    elastic = [len(fr.elastic_joints(tr.model)) for tr in tracks]
    check_magnify([tr.model for tr in tracks], options)
    azimuth, elevation, fovy = _orientation(tracks, options.camera)
    deflections = [fr.deflection(tr.model, q, tr.length) for tr, q in zip(tracks, logged, strict=True)]
    if options.magnify is None:
        as_logged = [fr.motion_points(tr.model, q, tr.length) for tr, q in zip(tracks, logged, strict=True)]
        k = fr.auto_magnification(deflections, fr.view_span(np.concatenate([p.reshape(-1, 3) for p in as_logged]), azimuth, elevation))
    else:
        k = float(options.magnify)
    poses = [fr.magnify(tr.model, q, k) for tr, q in zip(tracks, logged, strict=True)]
    points = np.concatenate([fr.motion_points(tr.model, q, tr.length).reshape(-1, 3) for tr, q in zip(tracks, poses, strict=True)])
    if not len(points):
        raise InputError(None, "model", tracks[0].name, "a model with visible geoms on moving bodies (nothing to film)")
    width, height = options.frame_layout.view_size
    framing = fr.frame_motion(points, azimuth, elevation, fovy, width / height)
    lead = tracks[0]
    factor = radius_scale(lead.model, framing.distance * lead.length, options.min_radius)
    magnification = Magnification(k, options.magnify is None, elastic[0], max(deflections))
    return Plan(taus, times, poses, framing, magnification, factor)


def _orientation(tracks: list[Track], camera: str) -> tuple[float, float, float]:
    """The named camera's orientation in the first model that has it (else the default view)."""
    for tr in tracks:
        if mujoco.mj_name2id(tr.model, mujoco.mjtObj.mjOBJ_CAMERA, camera) >= 0:
            return fr.orientation(tr.model, camera)
    return fr.orientation(tracks[0].model, camera)


# ------------------------------------------------------------------ captions
def caption_lines(track: Track, t: float, tau: float) -> list[str]:
    """A side-by-side half's system: its name, then its gravity, own time and the common tau."""
    number = track.label.removeprefix("system")
    return [f"system {number}: {track.name}", f"g = {track.g:.4g} m/s²   t = {t:.3f} s   τ = {tau:.3f}"]


def overlay_line(track: Track, t: float, role: str = "", solid: bool = True) -> str:
    """An overlay's line for one system: which it is, its colour and layer, its name, role, gravity and own time."""
    number = track.label.removeprefix("system")
    role = role or ("flight" if number == "1" else "prototype")
    layer = f"{COLOUR_WORDS[role]}, solid" if solid else f"{COLOUR_WORDS[role]} ghost"
    return f"system {number} ({layer}): {track.name}, {ROLE_NAMES[role]}   g = {track.g:.4g} m/s²   t = {t:.3f} s"


def mode_line(layout: str, magnification: Magnification, tau: float | None = None) -> str:
    """The layout and the magnification (and, for the overlay, the common tau)."""
    words = "overlay at one nondimensional scale (grey: both agree)" if layout == "overlay" else "side by side at one nondimensional scale"
    parts = ([f"τ = {tau:.3f}"] if tau is not None else []) + [words]
    return "   ".join(parts + ([magnification.text()] if magnification.text() else []))


def frame_captions(tracks: list[Track], times: list[float], tau: float, layout: str, magnification: Magnification) -> list[list[Line]]:
    """The caption band's columns for one frame."""
    if layout == "overlay":
        rl = track_roles(tracks)
        solid, ghost = layers(tracks)
        lines: list[Line] = [
            (overlay_line(tracks[i], times[i], rl[tracks[i].label], i == solid), ROLE_RGB[rl[tracks[i].label]]) for i in (solid, ghost)
        ]
        return [[*lines, (mode_line(layout, magnification, tau), None)]]
    return [[(s, None) for s in [*caption_lines(tr, t, tau), mode_line(layout, magnification)]] for tr, t in zip(tracks, times, strict=True)]


# ------------------------------------------------------------------ rendering
@dataclass
class RenderResult:
    video: Path
    info: Path
    keyframes: list[Path]
    n_frames: int
    fps: float
    layout: Layout
    backend: str
    tau: np.ndarray
    plan: Plan
    difference: Difference
    render_seconds: float  #: posing and rendering both systems (picture and mask), all frames
    total_seconds: float  #: everything, encoding included
    key_indices: list[int] = field(default_factory=list)  #: the frames of the key frames
    worst_index: int | None = None  #: the frame where one system alone covers the largest share of the arms' pixels
    roles: dict[str, str] = field(default_factory=dict)  #: each system's role (flight / prototype)

    @property
    def ms_per_frame(self) -> float:
        """Posing and rendering both systems for one frame (compositing, captions and encoding excluded)."""
        return 1e3 * self.render_seconds / self.n_frames

    def to_dict(self) -> dict[str, Any]:
        """What ``video.json`` holds."""
        h, w = self.layout.shape
        return {
            "video": self.video.name,
            "keyframes": [p.name for p in self.keyframes],
            "layout": self.layout.kind,
            "frame": {"width": w, "height": h, "caption_band": self.layout.caption},
            "fps": self.fps,
            "frames": self.n_frames,
            "tau": [float(self.tau[0]), float(self.tau[-1])],
            "magnification": asdict(self.plan.magnification) | {"caption": self.plan.magnification.text()},
            "framing": asdict(self.plan.framing) | {"units": "lengths over each system's reference length; angles in degrees"},
            "drawn_radius_factor": self.plan.radius_factor,
            "difference": self.difference.summary()
            | {"of": "system 1's and system 2's views as rendered (lossless, captions excluded); pixel values 0-255"},
            "backend": self.backend,
            "ms_per_frame": self.ms_per_frame,
            "roles": self.roles,
            "arm_pixels_of_view": float(np.mean(self.difference.union)) / (self.layout.view_size[0] * self.layout.view_size[1])
            if self.difference.union
            else 0.0,
            "colours": {label: COLOUR_WORDS[r] for label, r in self.roles.items()},
            "worst_frame": None
            if self.worst_index is None or not self.keyframes
            else {"file": WORST_NAME, "keyframe": WORST_NAME, "frame": self.worst_index, "tau": float(self.tau[self.worst_index]),
                  "arm_pixels_one_system_only": self.difference.share(self.worst_index),
                  "inset": "lower right: where each system's arm is (grey: both; its role colour: that system alone)"},
            "keyframe_info": self._keyframe_info(),
        }

    def _keyframe_info(self) -> list[dict[str, Any]]:
        """Each still's file, frame, tau and one-system share; the worst frame among them, in order of tau."""
        out = [{"file": p.name, "frame": k, "tau": float(self.tau[k]), "arm_pixels_one_system_only": self.difference.share(k), "worst": False}
               for p, k in zip(self.keyframes, self.key_indices, strict=True)]  # fmt: skip
        if self.worst_index is not None and self.keyframes:
            w = self.worst_index
            out.append({"file": WORST_NAME, "frame": w, "tau": float(self.tau[w]), "arm_pixels_one_system_only": self.difference.share(w), "worst": True})
        return sorted(out, key=lambda k: (k["frame"], k["worst"]))


def _old_outputs(folder: Path, force: bool) -> list[Path]:
    """The video, its ``video.json`` and key frames already in ``folder`` (an error unless ``force``)."""
    old = [p for p in (folder / VIDEO_NAME, folder / INFO_NAME, folder / WORST_NAME) if p.exists()] + sorted(folder.glob("keyframe_*.png"))
    if old and not force:
        raise OutputExistsError(f"{old[0]} exists; pass --force to overwrite the video and key frames")
    return old


def render_tracks(tracks: list[Track], folder: Path, options: VideoOptions = VideoOptions(), force: bool = False) -> RenderResult:
    """Render ``video.mp4``, ``video.json`` and ``keyframe_*.png`` of two tracks into ``folder``.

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
    layout = options.frame_layout
    n = options.n_frames
    start = time.perf_counter()
    pl = plan(tracks, options)
    key_idx = sorted({int(i) for i in np.linspace(0, n - 1, options.keyframes).round()}) if options.keyframes else []
    staged: list[Path] = []
    render_seconds = 0.0
    difference = Difference()
    views: list[View] = []
    solid, ghost = layers(tracks)
    rl = track_roles(tracks)
    colours = (ROLE_RGB[rl[tracks[solid].label]], ROLE_RGB[rl[tracks[ghost].label]])
    worst: tuple[float, int, np.ndarray, np.ndarray] | None = None  #: (share, frame index, frame, difference map)
    try:
        stage = Path(tempfile.mkdtemp(prefix=".render-", suffix=".partial", dir=folder))
    except OSError as exc:
        raise output_error(folder, exc, "write the video there") from None
    try:
        for tr in tracks:
            camera = pl.framing.camera(tr.length)
            views.append(View(tr.model, layout.view_size, camera, pl.framing.fovy, pl.radius_factor, options.shadow_size, gl_class))
        with (
            mediapy.VideoWriter(stage / VIDEO_NAME, shape=layout.shape, fps=options.fps, codec="h264", qp=options.qp) as writer,
            tqdm(total=n, desc=f"render {folder.name}", unit="frame", file=sys.stderr, disable=not options.progress) as bar,
        ):
            for k, tau in enumerate(pl.taus):
                t0 = time.perf_counter()
                rendered = [view.render(q[k]) for view, q in zip(views, pl.poses, strict=True)]
                (rgb1, mask1), (rgb2, mask2) = rendered
                render_seconds += time.perf_counter() - t0
                difference.add(rgb1, rgb2, mask1, mask2)
                (rgb_s, mask_s), (rgb_g, mask_g) = rendered[solid], rendered[ghost]
                pictures = [overlay(rgb_s, rgb_g, mask_s, mask_g, *colours)] if layout.kind == "overlay" else [rgb1, rgb2]
                columns = frame_captions(tracks, [float(t[k]) for t in pl.times], float(tau), layout.kind, pl.magnification)
                frame = compose(pictures, columns, layout)
                writer.add_image(frame)
                if worst is None or difference.share(k) > worst[0]:
                    worst = (difference.share(k), k, frame, difference_map(mask_s, mask_g, *colours))
                if k in key_idx:
                    path = stage / KEYFRAME_PATTERN.format(len(staged))
                    mediapy.write_image(path, frame)
                    staged.append(path)
                bar.update()
        if worst is not None and options.keyframes:
            mediapy.write_image(stage / WORST_NAME, with_inset(worst[2], worst[3], layout))
        keyframes = [folder / p.name for p in staged]
        result = RenderResult(
            folder / VIDEO_NAME, folder / INFO_NAME, keyframes, n, options.fps, layout, backend, pl.taus, pl, difference, render_seconds, 0.0
        )
        result.key_indices = key_idx
        result.worst_index = worst[1] if worst is not None else None
        result.roles = rl
        (stage / INFO_NAME).write_text(json_text(result.to_dict()))
        # Complete: replace the old outputs by the new ones.
        for p in old:
            p.unlink()
        for p, final in zip(staged, keyframes, strict=True):
            p.replace(final)
        if (stage / WORST_NAME).exists():
            (stage / WORST_NAME).replace(folder / WORST_NAME)
        (stage / INFO_NAME).replace(folder / INFO_NAME)
        (stage / VIDEO_NAME).replace(folder / VIDEO_NAME)
    except OSError as exc:
        raise output_error(folder, exc, "write the video") from None
    finally:
        for view in views:
            view.close()
        shutil.rmtree(stage, ignore_errors=True)
    result.total_seconds = time.perf_counter() - start
    return result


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
    d = res.difference.summary()
    mag = res.plan.magnification
    lines = [
        f"video: {res.video} ({res.layout.kind}, {res.n_frames} frames at {res.fps:g} fps = {res.n_frames / res.fps:.2f} s, {w}x{h}, "
        f"tau {res.tau[0]:.3g}..{res.tau[-1]:.3g}; {res.backend}, {res.ms_per_frame:.0f} ms/frame, {res.total_seconds:.1f} s in all)",
        f"  system 2 against system 1, pictures as rendered: mean |diff| {d['mean_abs_diff']:.3f} of 255 "
        f"(worst frame {d['worst_frame_mean_abs_diff']:.3f}); arm pixels covered by one system only "
        f"{100 * d['arm_pixels_one_system_only']:.2f}% (worst frame {100 * d['worst_frame_arm_pixels_one_system_only']:.2f}%)",
    ]
    if mag.elastic_joints:
        lines.append(f"  {mag.text()}: the largest deflection in the drawn frames is {100 * mag.largest_deflection:.2g}% of the reference length")
    if res.keyframes:
        lines.append(f"key frames: {', '.join(str(p) for p in res.keyframes)}")
    if res.worst_index is not None and res.keyframes:
        lines.append(f"worst frame (tau {res.tau[res.worst_index]:.3g}, {100 * res.difference.share(res.worst_index):.3g}% of the arms' pixels one system only): "
                     f"{res.video.parent / WORST_NAME}")  # fmt: skip
    return lines
