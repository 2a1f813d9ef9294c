"""Offscreen videos (issues 6 and 16): system 2 as a ghost over system 1 (or side by side), in
step in nondimensional time, at one nondimensional framing; a flexible link's bending magnified.

Short clips (1 s at 10 fps, 640x360 frames) of shipped experiments cut short: the rigid arm's
equivalent pair (``rigid_arm_sliding_mode.yaml``) and its negative control (M2 10% heavy on
Earth, at most 2.4e-2 rad of joint-angle error) to tau = 8, a gross control (M2 doubled), the
six-joint MJCF arm (``arm6_servo.yaml``) and its negative control (forearm 5% heavy, 1.1e-3 to
1.7e-3 rad) to 1 s, and the flexible link (``flexible_link_pd.yaml``) to 1.5 s.

The difference figures are those of the render itself (``video.json``): the two systems'
views as rendered, lossless, captions excluded. Measured on the development machine (egl
through Mesa llvmpipe), these clips:

=====================  ==============  ===============================
clip                   mean |diff|     arm pixels covered by one
                       (0-255)         system only (whole clip)
=====================  ==============  ===============================
rigid, equivalent      1.6e-5          0
rigid, negative        0.69            28%
rigid, gross (M2 x2)   1.8             85%
arm6, equivalent       0               0
arm6, negative         0.107           0.60%
flexible, equivalent   1.2e-6          0
=====================  ==============  ===============================

The bounds below come from these and from the full-size renders of every shipped experiment
(docs/video.md: the worst equivalent run there, 4.1e-4 grey levels and 0.0011% of the arm's
pixels): an equivalent clip must stay under 0.002 grey levels and 0.02% of the arm's pixels,
a negative control must exceed ten times those bounds (the six-joint arm's, the smaller, is 5x
and 3x above that): rasterisation round-off cannot pass for a difference, nor a one-pixel
fringe along the arm for a match. Tests that need an OpenGL context are skipped with the reason when none can be
created; the others (bad input, the missing-OpenGL message, options, framing and magnification
arithmetic) run everywhere.
"""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np
import pytest
import yaml
from conftest import EXPERIMENTS, absolute_sides
from PIL import Image

from equiv_bench.cli import build_parser, main
from equiv_bench.experiment.compare import References
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import run
from equiv_bench.models import build_model
from equiv_bench.output import framing, gl, video
from equiv_bench.output.frames import GHOST_RGB, SOLID_RGB, Layout, overlay
from equiv_bench.output.report import write_run
from equiv_bench.similitude.system import load_system

OPTIONS = video.VideoOptions(fps=10, seconds=1, width=640, height=360, keyframes=3, progress=False)
LAYOUT = OPTIONS.frame_layout
VIDEO_ARGS = ["--fps", "10", "--seconds", "1", "--width", "640", "--height", "360", "--keyframes", "3"]
#: Bounds on the difference figures (see the module docstring for the measured values).
EQUIVALENT_MAX = {"mean_abs_diff": 2e-3, "arm_pixels_one_system_only": 2e-4}
NEGATIVE_MIN = {key: 10 * bound for key, bound in EQUIVALENT_MAX.items()}


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def gl_backend() -> str:
    """The OpenGL backend; skips (with the reason) when no context can be created."""
    try:
        name, _ = video.select_backend()
    except video.RenderUnavailableError as exc:
        pytest.skip(f"render tests need an OpenGL context: {exc}")
    return name


def trimmed(src: str, dest: Path, name: str, duration: dict, errors: dict | None = None, video_on: bool = False) -> Path:
    """A shipped experiment cut to ``duration``, with absolute paths (and other as-built errors);
    with ``video_on``, ``output.video`` is set and no trajectories are written."""
    data = absolute_sides(yaml.safe_load((EXPERIMENTS / src).read_text()))
    if errors is not None:
        data["system2"]["errors"] = errors
    data.update(name=name, duration=duration, output={"plots": False, "trajectories": not video_on, "video": video_on})
    path = dest / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_cli(*argv: str) -> Path:
    """``equiv-bench run ... --json``; the run folder it reports."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["run", *argv, "--json", *VIDEO_ARGS]) == 0
    return Path(json.loads(buf.getvalue().strip().splitlines()[-1])["run_dir"])


def api_run(path: Path, results: Path, options: video.VideoOptions = OPTIONS) -> Path:
    folder = write_run(run(load_experiment(path)), results)
    video.render_run(folder, options)
    return folder


RIGID = {"tau": 8}
ARM6 = {"system1": "1 s"}


@pytest.fixture(scope="module")
def runs(gl_backend: str, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Run folders with a rendered overlay clip."""
    tmp = tmp_path_factory.mktemp("video")
    results = tmp / "results"
    out = {
        # The equivalent pair through `equiv-bench run --video`.
        "rigid_equivalent": run_cli(str(trimmed("rigid_arm_sliding_mode.yaml", tmp, "eq_pair", RIGID)), "--results", str(results), "--video"),
        # The shipped negative controls through the Python API.
        "rigid_negative": api_run(trimmed("rigid_arm_negative_control.yaml", tmp, "neg_control", RIGID), results),
        "arm6_equivalent": api_run(trimmed("arm6_servo.yaml", tmp, "arm6_eq", ARM6), results),
        "arm6_negative": api_run(trimmed("arm6_negative_control.yaml", tmp, "arm6_neg", ARM6), results),
        "flexible": api_run(trimmed("flexible_link_pd.yaml", tmp, "flex", {"system1": "1.5 s"}), results),
    }
    # A gross control, with output.video set in the experiment file (no --video flag) and no
    # trajectories.npz: `run` renders from the run in memory.
    gross_file = trimmed("rigid_arm_sliding_mode.yaml", tmp, "gross_control", RIGID, errors={"M2": 1.0}, video_on=True)
    out["rigid_gross"] = run_cli(str(gross_file), "--results", str(results))
    assert not (out["rigid_gross"] / "trajectories.npz").exists()
    return out


def info(folder: Path) -> dict:
    return json.loads((folder / video.INFO_NAME).read_text())


def read_video(path: Path) -> tuple[dict, list[np.ndarray]]:
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, [np.frombuffer(raw, np.uint8).reshape(h, w, 3).astype(np.int16) for raw in gen]


def keyframes(folder: Path) -> list[np.ndarray]:
    return [np.asarray(Image.open(p)) for p in sorted(folder.glob("keyframe_*.png"))]


def amber_alone(view: np.ndarray) -> np.ndarray:
    """Where an overlay view is amber: system 1's moving geometry with no ghost over it (where the
    two coincide the tints mix to grey), or the model's own orange (a static joint sphere)."""
    v = view.astype(np.int16)
    return (v[..., 0] - v[..., 2] > 80) & (v[..., 0] > 120)


# ------------------------------------------------------------------ the clip
@pytest.mark.render
def test_clip_is_h264_with_even_16_9_frames(runs: dict[str, Path]) -> None:
    for folder in runs.values():
        path = folder / "video.mp4"
        assert imageio_ffmpeg.count_frames_and_secs(str(path)) == (OPTIONS.n_frames, pytest.approx(OPTIONS.seconds))
        meta, frames = read_video(path)
        assert meta["codec"] == "h264" and meta["fps"] == pytest.approx(OPTIONS.fps)
        assert meta["size"] == (640, 360) and len(frames) == 10
        keys = sorted(folder.glob("keyframe_*.png"))
        assert [p.name for p in keys] == ["keyframe_000.png", "keyframe_001.png", "keyframe_002.png"]
        assert all(np.asarray(Image.open(p)).shape == (360, 640, 3) for p in keys)
        meta_json = info(folder)
        assert meta_json["layout"] == "overlay" and meta_json["frame"] == {"width": 640, "height": 360, "caption_band": LAYOUT.caption}
        assert not list(folder.glob(".*partial*"))


def test_default_frames_are_720p_and_every_size_is_even() -> None:
    default = video.VideoOptions()
    assert (default.width, default.height, default.layout) == (1280, 720, "overlay")
    for kind in ("overlay", "side-by-side"):
        for w, h in [(1280, 720), (640, 360), (1920, 1080), (322, 182)]:
            lay = Layout.of(kind, w, h)
            assert lay.caption % 2 == 0 and lay.shape == (h, w)
            vw, vh = lay.view_size
            assert vh == h - lay.caption and vw * (1 if kind == "overlay" else 2) <= w


# ------------------------------------------------------------------ equivalent against negative control
@pytest.mark.render
@pytest.mark.parametrize("arm", ["rigid", "arm6"])
def test_equivalent_ghost_lies_on_the_solid(runs: dict[str, Path], arm: str) -> None:
    diff = info(runs[f"{arm}_equivalent"])["difference"]
    for key, bound in EQUIVALENT_MAX.items():
        assert diff[key] <= bound, (key, diff)


@pytest.mark.render
@pytest.mark.parametrize("arm", ["rigid", "arm6"])
def test_negative_control_looks_different(runs: dict[str, Path], arm: str) -> None:
    """The negative control's ghost and solid differ at least 10x more than an equivalent pair may."""
    eq = info(runs[f"{arm}_equivalent"])["difference"]
    neg = info(runs[f"{arm}_negative"])["difference"]
    for key, bound in NEGATIVE_MIN.items():
        assert neg[key] >= bound, (key, neg)
        assert neg[key] >= 10 * max(eq[key], EQUIVALENT_MAX[key]), (key, neg, eq)
    # And in the composed frames (lossless key frames, at the same taus): amber, system 1 alone,
    # shows where the equivalent pair has none.
    pairs = zip(keyframes(runs[f"{arm}_negative"]), keyframes(runs[f"{arm}_equivalent"]), strict=True)
    amber = [int((amber_alone(LAYOUT.view(n)) & ~amber_alone(LAYOUT.view(e))).sum()) for n, e in pairs]
    assert max(amber) >= 50, amber


@pytest.mark.render
def test_gross_control_is_plainly_visible(runs: dict[str, Path]) -> None:
    gross = info(runs["rigid_gross"])["difference"]
    neg = info(runs["rigid_negative"])["difference"]
    assert gross["arm_pixels_one_system_only"] > 2 * neg["arm_pixels_one_system_only"] > 0.1, (gross, neg)


def test_overlay_tints_each_system_and_outlines_the_ghost() -> None:
    """Pure compositing: amber alone where only system 1 is, blue alone where only system 2 is."""
    grey = np.full((40, 60, 3), 150, dtype=np.uint8)
    solid, ghost = np.zeros((40, 60), bool), np.zeros((40, 60), bool)
    solid[10:30, 5:25] = True
    ghost[10:30, 20:40] = True
    out = overlay(grey, grey, solid, ghost).astype(int)
    assert np.all(out[~(solid | ghost)] == 150)  # the background as rendered
    only1 = out[15:25, 8:17]
    assert np.all(only1[..., 0] - only1[..., 2] > 80)  # amber
    assert np.all(out[20, 39] == GHOST_RGB) and not np.array_equal(out[11, 30], GHOST_RGB)  # the ghost's outline, not its inside
    inside_ghost = out[15:25, 28:37]
    assert np.all(inside_ghost[..., 2] - inside_ghost[..., 0] > 60)  # blue
    both = out[15:25, 21:24]
    assert np.all(np.abs(both[..., 0] - both[..., 2]) < np.abs(only1[..., 0] - only1[..., 2]).min())  # mixed
    assert SOLID_RGB[0] > SOLID_RGB[2] and GHOST_RGB[2] > GHOST_RGB[0]


# ------------------------------------------------------------------ side by side
@pytest.mark.render
def test_side_by_side_halves(runs: dict[str, Path], tmp_path: Path) -> None:
    """The side-by-side layout: identical halves for an equivalent pair, different for a negative control."""
    sbs = [*VIDEO_ARGS[:2], "--seconds", "1", *VIDEO_ARGS[4:], "--layout", "side-by-side", "--keyframes", "2"]
    figures = {}
    for kind in ("rigid_equivalent", "rigid_negative"):
        folder = tmp_path / kind
        shutil.copytree(runs[kind], folder)
        assert main(["render", str(folder), "--force", *sbs]) == 0
        meta = info(folder)
        assert meta["layout"] == "side-by-side"
        figures[kind] = meta["difference"]
        halves = [(LAYOUT_SBS.view(f, 0).astype(int), LAYOUT_SBS.view(f, 1).astype(int)) for f in keyframes(folder)]
        clear = max(int((np.abs(a - b).max(axis=2) > 40).sum()) for a, b in halves)  # pixels clearly different
        if kind == "rigid_equivalent":
            assert clear <= 3, clear  # lossless key frames: the same picture up to rasterisation round-off (measured 0-1)
        else:
            assert clear >= 100, clear
    assert figures["rigid_negative"]["arm_pixels_one_system_only"] > 10 * max(figures["rigid_equivalent"]["arm_pixels_one_system_only"], 1e-3)


LAYOUT_SBS = Layout.of("side-by-side", 640, 360)


# ------------------------------------------------------------------ magnification
@pytest.mark.render
def test_flexible_link_bending_is_magnified_alike(runs: dict[str, Path]) -> None:
    folder = runs["flexible"]
    mag = info(folder)["magnification"]
    bends = 2 * load_system(EXPERIMENTS / "systems" / "flexible_link_earth.yaml").options["segments"]  # two planes
    assert mag["auto"] and mag["elastic_joints"] == bends and mag["k"] == 10, mag
    assert mag["caption"] == "bending drawn ×10 (auto)"
    # The largest deflection the video measures is the run's own logged tip deflection (over the clip's frames).
    tracks = video.load_tracks(folder)
    with np.load(folder / "trajectories.npz") as npz:
        logged = float(np.linalg.norm(npz["system1/hat_deflection"], axis=1).max())
    assert 0.5 * logged <= mag["largest_deflection"] <= logged * (1 + 1e-6), (mag, logged)
    tr = tracks[0]
    stride = max(1, len(tr.qpos) // 400)
    assert framing.deflection(tr.model, tr.qpos[::stride], tr.length) == pytest.approx(logged, rel=0.02)
    # Drawn k times larger: the small-angle deflection is linear in the bend angles.
    q = tr.qpos[:: len(tr.qpos) // 20]
    drawn = framing.deflection(tr.model, framing.magnify(tr.model, q, 10.0), tr.length)
    assert drawn == pytest.approx(10 * framing.deflection(tr.model, q, tr.length), rel=0.03)
    # Equivalent systems: the same nondimensional deflection.
    assert framing.deflection(tracks[1].model, tracks[1].at(tracks[0].tau[::stride])[1], tracks[1].length) == pytest.approx(
        framing.deflection(tr.model, tr.at(tracks[0].tau[::stride])[1], tr.length), rel=1e-6
    )
    diff = info(folder)["difference"]
    assert diff["arm_pixels_one_system_only"] <= EQUIVALENT_MAX["arm_pixels_one_system_only"], diff


def test_magnify_scales_only_the_elastic_joints(link_design: object) -> None:
    model = build_model(link_design.system1)  # type: ignore[attr-defined]
    elastic = framing.elastic_joints(model)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in elastic]
    assert len(names) == 2 * link_design.system1.options["segments"] and all(n.startswith("bend") for n in names)  # type: ignore[attr-defined]
    assert "joint1" not in names and "joint2" not in names  # the actuated hub joints
    rng = np.random.default_rng(1)
    q = rng.normal(scale=0.01, size=(3, model.nq))
    out = framing.magnify(model, q, 7.0)
    adr = model.jnt_qposadr[elastic]
    rest = model.qpos_spring[adr]
    np.testing.assert_allclose(out[:, adr], rest + 7.0 * (q[:, adr] - rest))
    others = np.setdiff1d(np.arange(model.nq), adr)
    np.testing.assert_array_equal(out[:, others], q[:, others])


@pytest.mark.parametrize(("raw", "nice"), [(0.3, 1), (1.0, 1), (1.3, 1), (1.6, 2), (3.0, 2), (3.3, 5), (8.8, 10), (14, 10), (16, 20), (4e4, 1000)])
def test_auto_magnification_is_a_round_number(raw: float, nice: float) -> None:
    assert framing.nice_magnification(raw) == nice


def test_rigid_arm_is_not_magnified(arm_design: object) -> None:
    model = build_model(arm_design.system1)  # type: ignore[attr-defined]
    assert len(framing.elastic_joints(model)) == 0
    assert framing.deflection(model, np.zeros((2, model.nq)), 1.0) == 0.0
    assert framing.auto_magnification([0.0, 0.0], 1.0) == 1.0


# ------------------------------------------------------------------ framing
@pytest.mark.render
@pytest.mark.parametrize("kind", ["rigid_negative", "arm6_equivalent", "flexible"])
def test_framing_fills_the_frame_and_is_what_mujoco_draws(runs: dict[str, Path], kind: str, gl_backend: str) -> None:
    tracks = video.load_tracks(runs[kind])
    pl = video.plan(tracks, OPTIONS)
    w, h = LAYOUT.view_size
    points = [framing.motion_points(tr.model, q, tr.length) for tr, q in zip(tracks, pl.poses, strict=True)]
    xy = pl.framing.project(np.concatenate(points).reshape(-1, 3), w / h)
    half_extent = np.maximum(np.abs(xy.min(axis=0)), np.abs(xy.max(axis=0)))
    assert half_extent.max() == pytest.approx(framing.FILL, abs=0.01), half_extent  # the limiting dimension
    assert np.all(half_extent <= framing.FILL + 0.01)
    assert np.abs(xy.min(axis=0) + xy.max(axis=0)).max() < 0.05  # centred
    # MuJoCo's own picture of the first system at the frame of widest reach matches the projection.
    _, gl_class = gl.select_backend()
    tr = tracks[0]
    k = int(np.argmax([np.ptp(pl.framing.project(p, w / h)[:, 0]) for p in points[0]]))
    view = gl.View(tr.model, (w, h), pl.framing.camera(tr.length), pl.framing.fovy, 1.0, 256, gl_class)
    try:
        _, mask = view.render(pl.poses[0][k])
    finally:
        view.close()
    rows, cols = np.nonzero(mask)
    # Image coordinates of the drawn geometry's extent: x -1..1 left to right, y -1..1 bottom to top.
    drawn = np.array([[2 * (cols.min() + 0.5) / w - 1, 1 - 2 * (rows.max() + 0.5) / h], [2 * (cols.max() + 0.5) / w - 1, 1 - 2 * (rows.min() + 0.5) / h]])
    corners = pl.framing.project(points[0][k], w / h)
    # The bounding-box corners enclose the drawn geometry, and not by much (a box corner lies outside a capsule).
    assert np.all(corners.min(axis=0) - 0.02 <= drawn[0]) and np.all(drawn[1] <= corners.max(axis=0) + 0.02), (drawn, corners)
    assert drawn[1, 0] - drawn[0, 0] > 0.75 * np.ptp(corners[:, 0])


def test_one_nondimensional_framing_scales_with_each_length() -> None:
    f = framing.Framing((0.4, 0.1, 0.2), 2.5, 90.0, -10.0, 45.0)
    cams = [f.camera(L) for L in (1.0, 5.7)]
    np.testing.assert_allclose(cams[1].lookat, 5.7 * np.asarray(cams[0].lookat))
    assert cams[1].distance == pytest.approx(5.7 * cams[0].distance)
    assert (cams[1].azimuth, cams[1].elevation) == (cams[0].azimuth, cams[0].elevation)


def test_free_camera_axes_match_the_model_side_camera(arm_design: object) -> None:
    """The orientation read from the model's camera gives MuJoCo's free-camera axes that point the same way."""
    model = build_model(arm_design.system1)  # type: ignore[attr-defined]
    azimuth, elevation, fovy = framing.orientation(model, video.CAMERA)
    right, up, forward = framing.axes(azimuth, elevation)
    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, video.CAMERA)
    xmat = model.cam_mat0[cam].reshape(3, 3)
    np.testing.assert_allclose(np.column_stack([right, up, -forward]), xmat, atol=1e-9)
    assert fovy == model.cam_fovy[cam]
    assert framing.orientation(model, "no_such_camera")[:2] == framing.DEFAULT_VIEW


@pytest.mark.parametrize("fixture", ["arm_design", "link_design"])
def test_side_camera_is_placed_in_proportion_to_the_length_scale(fixture: str, request: pytest.FixtureRequest) -> None:
    """Both kinds: the model camera (from the model's centre) and the drawn radii scale like the
    system's length, so two equivalent systems are framed, and drawn, identically."""
    design = request.getfixturevalue(fixture)
    models = [build_model(s) for s in (design.system1, design.system2)]
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, video.CAMERA) for m in models]
    assert min(ids) >= 0
    lengths = [References.of(s).length for s in (design.system1, design.system2)]
    ratio = lengths[1] / lengths[0]
    rel = [m.cam_pos[i] - m.stat.center for m, i in zip(models, ids, strict=True)]
    np.testing.assert_allclose(rel[1], ratio * rel[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(models[1].cam_quat[ids[1]], models[0].cam_quat[ids[0]], atol=1e-12)
    assert models[1].cam_fovy[ids[1]] == models[0].cam_fovy[ids[0]]
    scales = [gl.radius_scale(m, 2.0 * L, OPTIONS.min_radius) for m, L in zip(models, lengths, strict=True)]
    assert scales[1] == pytest.approx(scales[0], rel=1e-9)


# ------------------------------------------------------------------ captions
@pytest.mark.render
def test_captions_give_each_system_its_own_time_at_the_same_tau(runs: dict[str, Path]) -> None:
    tracks = video.load_tracks(runs["rigid_equivalent"])
    taus = video.tau_grid(tracks, OPTIONS.n_frames)
    assert taus[0] == 0 and taus[-1] == pytest.approx(8, rel=1e-3)
    (t1, q1), (t2, q2) = (tr.at(taus) for tr in tracks)
    np.testing.assert_allclose(q1, q2, atol=1e-9)  # equivalent: the same angles at the same tau
    # Each system its own real time, one time scale between them (the Moon's seconds over Earth's).
    np.testing.assert_allclose(t1, 4.63827 * t2, rtol=1e-5)
    assert [tr.name for tr in tracks] == ["moon_arm", "earth_arm"]
    assert [round(tr.g, 2) for tr in tracks] == [1.64, 9.81]
    k = 5
    assert video.caption_lines(tracks[0], t1[k], taus[k]) == ["system 1: moon_arm", f"g = 1.64 m/s²   t = {t1[k]:.3f} s   τ = {taus[k]:.3f}"]
    none = video.Magnification(1.0, True, 0, 0.0)
    columns = video.frame_captions(tracks, [t1[k], t2[k]], taus[k], "overlay", none)
    assert len(columns) == 1
    (line1, c1), (line2, c2), (line3, c3) = columns[0]
    assert line1 == f"system 1 (amber, solid): moon_arm, flight arm   g = 1.64 m/s²   t = {t1[k]:.3f} s" and c1 == SOLID_RGB
    assert line2 == f"system 2 (blue ghost): earth_arm, prototype   g = 9.81 m/s²   t = {t2[k]:.3f} s" and c2 == GHOST_RGB
    assert line3.startswith(f"τ = {taus[k]:.3f}   overlay at one nondimensional scale") and "bending" not in line3 and c3 is None
    bent = video.Magnification(10.0, False, 20, 0.017)
    sbs = video.frame_captions(tracks, [t1[k], t2[k]], taus[k], "side-by-side", bent)
    assert len(sbs) == 2 and all(col[2][0] == "side by side at one nondimensional scale   bending drawn ×10" for col in sbs)
    assert info(runs["rigid_equivalent"])["magnification"]["caption"] == ""


# ------------------------------------------------------------------ the command line
def _video_flags(command: str) -> set[str]:
    sub = next(a for a in build_parser(command)._actions if a.dest == "command")
    parser = sub.choices[command]  # type: ignore[attr-defined]
    return {s for a in parser._actions for s in a.option_strings}


def test_render_and_run_take_the_same_video_options() -> None:
    render, run_ = _video_flags("render"), _video_flags("run")
    video_flags = {"--layout", "--magnify", "--fps", "--width", "--height", "--seconds", "--keyframes", "--min-radius", "--no-progress"}
    assert video_flags <= render and video_flags <= run_
    assert render - video_flags == {"-h", "--help", "--force"}


@pytest.mark.render
def test_render_refuses_to_overwrite_without_force(runs: dict[str, Path], capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    folder = tmp_path / "neg"
    shutil.copytree(runs["rigid_negative"], folder)
    before = (folder / "video.mp4").stat().st_mtime_ns
    assert main(["render", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "video.mp4 exists; pass --force" in err
    assert (folder / "video.mp4").stat().st_mtime_ns == before
    small = ["--fps", "5", "--seconds", "1", "--width", "320", "--height", "180", "--keyframes", "1"]
    assert main(["render", str(folder), "--force", *small]) == 0
    out = capsys.readouterr().out
    assert "video:" in out and "arm pixels covered by one system only" in out
    assert imageio_ffmpeg.count_frames_and_secs(str(folder / "video.mp4")) == (5, pytest.approx(1.0))
    assert [p.name for p in folder.glob("keyframe_*.png")] == ["keyframe_000.png"]  # the old ones are gone
    assert info(folder)["frames"] == 5


@pytest.mark.render
def test_magnify_on_a_rigid_arm_is_one_clear_line(runs: dict[str, Path], capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    folder = tmp_path / "eq"
    shutil.copytree(runs["rigid_equivalent"], folder)
    before = (folder / "video.mp4").read_bytes()
    assert main(["render", str(folder), "--force", "--magnify", "5", "--seconds", "0.2", "--fps", "10", "--keyframes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--magnify" in err and "no elastic joints" in err
    assert (folder / "video.mp4").read_bytes() == before and not list(folder.glob(".*partial*"))


def test_render_rejects_a_folder_that_is_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "report.json").write_text("{}")
    for target in (tmp_path, tmp_path / "missing"):
        assert main(["render", str(target)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1
        assert "RUN_DIR" in err and "a run folder written by 'equiv-bench run'" in err
    assert not (tmp_path / "video.mp4").exists()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--width", "321"], "--width: got 321; expected an even number"),
        (["--height", "40"], "--height: got 40; expected at least"),
        (["--magnify", "0.5"], "--magnify: got 0.5; expected auto, or a factor from 1"),
        (["--magnify", "lots"], "expected auto or a number"),
        (["--layout", "mosaic"], "invalid choice: 'mosaic'"),
    ],
)
def test_render_rejects_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], words: str) -> None:
    try:
        status = main(["render", str(tmp_path), *args])
    except SystemExit as exc:  # argparse's own check (a choice, a type): exit 2 with usage
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2 and words in err and "Traceback" not in err


def test_no_opengl_is_one_clear_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setattr(gl, "_probe", lambda name: f"simulated: no {name}")
    video.select_backend.cache_clear()
    try:
        with pytest.raises(video.RenderUnavailableError) as exc:
            video.select_backend()
    finally:
        video.select_backend.cache_clear()
    msg = str(exc.value)
    assert "\n" not in msg
    assert "MUJOCO_GL=egl: simulated: no egl" in msg and "MUJOCO_GL=osmesa: simulated: no osmesa" in msg
    assert "libegl1" in msg and "libgl1-mesa-dri" in msg and "libosmesa6" in msg


# ------------------------------------------------------------------ pictures people can see (issue 26)
#: Floors of a visible clip: the mean brightness of the decoded frames (0-255; the dark clips before
#: issue 26 measured 4-7) and the arms' share of the view's pixels (their segmentation masks,
#: either system; 0.4-1.4% before). Measured on these 640x360 clips: see docs/video.md.
MIN_MEAN_BRIGHTNESS = 150.0
MIN_ARM_SHARE = 0.015


@pytest.mark.render
@pytest.mark.parametrize("clip", ["rigid_negative", "arm6_negative", "flexible"])
def test_clip_is_light_and_the_arm_is_large_enough_to_see(runs: dict[str, Path], clip: str) -> None:
    folder = runs[clip]
    _, frames = read_video(folder / "video.mp4")
    brightness = float(np.mean([f.mean() for f in frames]))
    assert brightness >= MIN_MEAN_BRIGHTNESS, brightness
    share = info(folder)["arm_pixels_of_view"]
    assert share >= MIN_ARM_SHARE, share
    # The negative control of the floor: the arm's share is of the view, not of the whole frame, and
    # the background is not white paper: a blank view would fail the share while passing the brightness.
    assert share < 0.5 and brightness < 250


@pytest.mark.render
@pytest.mark.parametrize("clip", ["rigid_negative", "arm6_negative", "rigid_equivalent"])
def test_worst_frame_is_among_the_key_frames_with_its_inset(runs: dict[str, Path], clip: str) -> None:
    folder = runs[clip]
    meta = info(folder)
    keys = meta["keyframe_info"]
    worst = [k for k in keys if k["worst"]]
    assert len(worst) == 1 and (folder / worst[0]["file"]).is_file()
    assert worst[0]["arm_pixels_one_system_only"] == pytest.approx(meta["difference"]["worst_frame_arm_pixels_one_system_only"])
    assert all(k["arm_pixels_one_system_only"] <= worst[0]["arm_pixels_one_system_only"] for k in keys)
    assert [k["tau"] for k in keys] == sorted(k["tau"] for k in keys)  # the strip in order of tau
    html = (folder / "report.html").read_text()
    assert 'class="worst"' in html and worst[0]["file"] in html
    still = np.asarray(Image.open(folder / worst[0]["file"]))
    assert still.shape == (360, 640, 3)
    if clip != "rigid_equivalent":
        # the inset (lower right) shows the one-system-only pixels in the role colours
        inset = still[-110:, -200:].astype(np.int16)
        coloured = (np.abs(inset[..., 0] - inset[..., 2]) > 80).sum()
        assert coloured >= 5, coloured


@pytest.mark.render
def test_the_flight_arm_is_amber_and_the_prototype_blue_in_every_clip(runs: dict[str, Path]) -> None:
    """The rigid arm's system 1 is the Moon (flight) arm, arm6's system 1 the Earth model: the roles, not the labels, pick the colours."""
    rigid, arm6 = info(runs["rigid_negative"]), info(runs["arm6_negative"])
    assert rigid["roles"] == {"system1": "flight", "system2": "prototype"} and rigid["colours"] == {"system1": "amber", "system2": "blue"}
    assert arm6["roles"] == {"system1": "prototype", "system2": "flight"} and arm6["colours"] == {"system1": "blue", "system2": "amber"}
