"""Offscreen videos (issue 6): both systems side by side, in step in nondimensional time.

Short clips (1 s at 10 fps, 320x240 per half) of three experiments trimmed to tau = 8 (the
arm has reached its goal by then; the shipped ones run to tau = 23): the equivalent pair of
``rigid_arm_sliding_mode.yaml``, the shipped negative control (M2 10% heavy on Earth, at most
2.4e-2 rad of joint-angle error) and a gross one (M2 doubled, 0.26 rad). Frames are read back
from the mp4 with imageio-ffmpeg and compared half against half, caption bands masked.

Measured on the development machine (egl through Mesa llvmpipe), per clip:

==================  ===========  ==================  ===================  ============
experiment          mean |diff|  clearly different   key frames (PNG):    PNG: clearly
                    (0-255)      pixels, median      max |diff|           different,
                                 frame (of 76,800)                        worst frame
==================  ===========  ==================  ===================  ============
equivalent          0.019        0                   1                    0
negative control    0.092        43                  119                  58
gross control       0.50         379                 242                  407
==================  ===========  ==================  ===================  ============

"Clearly different": |diff| > 40 grey levels in some channel.

So the equivalent halves are identical up to rendering round-off (lossless key frames) and
h264 noise; the shipped negative control's halves differ in some 40-90 pixels along the
forearm while the arm moves, the tip shifted by about 2 pixels at this size (measurable, hardly visible at a
glance); the gross control is plainly visible. Tests that need an OpenGL context are skipped with the reason when
none can be created; the others (bad input, the missing-OpenGL message, camera placement) run
everywhere.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np
import pytest
import yaml
from PIL import Image

from equiv_bench.cli import main
from equiv_bench.experiment.compare import References
from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import run
from equiv_bench.models import build_model
from equiv_bench.output import video
from equiv_bench.output.report import write_run

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
OPTIONS = video.VideoOptions(fps=10, seconds=1, width=320, height=240, keyframes=3, progress=False)
LAYOUT = video.Layout.of(OPTIONS)
VIDEO_ARGS = ["--fps", "10", "--seconds", "1", "--width", "320", "--height", "240", "--keyframes", "3"]
CLEARLY_DIFFERENT = 40  #: grey levels: well above h264 noise on matching edges


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def gl() -> str:
    """The OpenGL backend; skips (with the reason) when no context can be created."""
    try:
        name, _ = video.select_backend()
    except video.RenderUnavailableError as exc:
        pytest.skip(f"render tests need an OpenGL context: {exc}")
    return name


def trimmed(src: str, dest: Path, name: str, errors: dict[str, float] | None = None, video_on: bool = False) -> Path:
    """A shipped experiment cut to tau = 8 with absolute paths (and other as-built errors); with
    ``video_on``, ``output.video`` is set and no trajectories are written."""
    data = yaml.safe_load((EXPERIMENTS / src).read_text())
    system2 = data["system2"] | {"design": str(EXPERIMENTS / data["system2"]["design"])}
    if errors is not None:
        system2["errors"] = errors
    data.update(
        name=name,
        duration={"tau": 8},
        system1=str(EXPERIMENTS / data["system1"]),
        system2=system2,
        output={"plots": False, "trajectories": not video_on, "video": video_on},
    )
    path = dest / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def run_cli(*argv: str) -> Path:
    """``equiv-bench run ... --json``; the run folder it reports."""
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["run", *argv, "--json", *VIDEO_ARGS]) == 0
    return Path(json.loads(buf.getvalue().strip().splitlines()[-1])["run_dir"])


@pytest.fixture(scope="module")
def runs(gl: str, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Run folders with a rendered clip: ``equivalent``, ``negative``, ``gross``."""
    tmp = tmp_path_factory.mktemp("video")
    results = str(tmp / "results")
    # The equivalent pair through `equiv-bench run --video`.
    equivalent = run_cli(str(trimmed("rigid_arm_sliding_mode.yaml", tmp, "eq_pair")), "--results", results, "--video")
    # The shipped negative control through the Python API.
    negative = write_run(run(load_experiment(trimmed("rigid_arm_negative_control.yaml", tmp, "neg_control"))), Path(results))
    video.render_run(negative, OPTIONS)
    # A gross control, with output.video set in the experiment file (no --video flag) and no
    # trajectories.npz: `run` renders from the run in memory.
    gross_file = trimmed("rigid_arm_sliding_mode.yaml", tmp, "gross_control", errors={"M2": 1.0}, video_on=True)
    gross = run_cli(str(gross_file), "--results", results)
    assert not (gross / "trajectories.npz").exists()
    return {"equivalent": equivalent, "negative": negative, "gross": gross}


def read_video(path: Path) -> tuple[dict, list[np.ndarray]]:
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    return meta, [np.frombuffer(raw, np.uint8).reshape(h, w, 3).astype(np.int16) for raw in gen]


def half_differences(frames: list[np.ndarray]) -> tuple[float, int]:
    """``(mean |left - right| over all frames and pixels, median over frames of the clearly
    different pixels)``, captions masked. The median ignores a rare h264 artefact on one frame
    (seen once: one row along a sharp edge of an otherwise identical pair)."""
    diffs = [np.abs(LAYOUT.half(f, 0) - LAYOUT.half(f, 1)) for f in frames]
    mean = float(np.mean([d.mean() for d in diffs]))
    counts = [int((d.max(axis=2) > CLEARLY_DIFFERENT).sum()) for d in diffs]
    return mean, int(np.median(counts))


def keyframe_differences(folder: Path) -> tuple[int, int]:
    """``(max |left - right|, most clearly different pixels)`` over the lossless PNG key frames."""
    frames = [np.asarray(Image.open(p)).astype(np.int16) for p in sorted(folder.glob("keyframe_*.png"))]
    diffs = [np.abs(LAYOUT.half(f, 0) - LAYOUT.half(f, 1)) for f in frames]
    return max(int(d.max()) for d in diffs), max(int((d.max(axis=2) > CLEARLY_DIFFERENT).sum()) for d in diffs)


# ------------------------------------------------------------------ the clip
@pytest.mark.render
def test_clip_is_h264_with_the_expected_frames_and_duration(runs: dict[str, Path]) -> None:
    for folder in runs.values():
        path = folder / "video.mp4"
        assert imageio_ffmpeg.count_frames_and_secs(str(path)) == (OPTIONS.n_frames, pytest.approx(OPTIONS.seconds))
        meta, frames = read_video(path)
        assert meta["codec"] == "h264"
        assert meta["fps"] == pytest.approx(OPTIONS.fps)
        assert meta["size"] == (2 * OPTIONS.width, LAYOUT.caption + OPTIONS.height)
        assert len(frames) == OPTIONS.n_frames == 10
        keys = sorted(folder.glob("keyframe_*.png"))
        assert [p.name for p in keys] == ["keyframe_000.png", "keyframe_001.png", "keyframe_002.png"]
        assert all(np.asarray(Image.open(p)).shape == (*LAYOUT.shape, 3) for p in keys)
        assert not list(folder.glob(".*partial*"))


@pytest.mark.render
def test_equivalent_halves_match(runs: dict[str, Path]) -> None:
    mean, count = half_differences(read_video(runs["equivalent"] / "video.mp4")[1])
    assert mean < 0.1, f"mean |diff| {mean:.4f} (measured 0.019)"
    assert count <= 5, f"median {count} clearly different pixels (measured 0)"
    # The key frames are lossless: the halves are the same picture up to rasterisation round-off.
    peak, clear = keyframe_differences(runs["equivalent"])
    assert peak <= 2 and clear == 0, (peak, clear)  # measured 1, 0


@pytest.mark.render
def test_negative_controls_halves_differ(runs: dict[str, Path]) -> None:
    eq_mean, eq_count = half_differences(read_video(runs["equivalent"] / "video.mp4")[1])
    neg_mean, neg_count = half_differences(read_video(runs["negative"] / "video.mp4")[1])
    gross_mean, gross_count = half_differences(read_video(runs["gross"] / "video.mp4")[1])
    # Shipped negative control (2.4e-2 rad): a small difference along the forearm, but never
    # the noise of the equivalent pair.
    assert neg_count >= 15 and neg_count >= 10 * (eq_count + 1), (neg_count, eq_count)  # measured 43 vs 0
    assert neg_mean > 2 * eq_mean, (neg_mean, eq_mean)  # measured 0.092 vs 0.019
    assert keyframe_differences(runs["negative"])[1] >= 20  # measured 58
    # Gross control (0.26 rad): plainly visible.
    assert gross_count >= 200 and gross_mean > 0.25, (gross_count, gross_mean)  # measured 379, 0.50


@pytest.mark.render
def test_each_half_is_its_own_system_at_the_same_tau(runs: dict[str, Path]) -> None:
    tracks = video.load_tracks(runs["equivalent"])
    taus = video.tau_grid(tracks, OPTIONS.n_frames)
    assert taus[0] == 0 and taus[-1] == pytest.approx(8, rel=1e-3)
    (t1, q1), (t2, q2) = (tr.at(taus) for tr in tracks)
    np.testing.assert_allclose(q1, q2, atol=1e-9)  # equivalent: the same angles at the same tau
    # Each half its own real time, one time scale between them (the Moon's seconds over Earth's).
    np.testing.assert_allclose(t1, 4.63827 * t2, rtol=1e-5)
    assert [tr.name for tr in tracks] == ["moon_arm", "earth_arm"]
    assert [round(tr.g, 2) for tr in tracks] == [1.64, 9.81]
    k = 5
    assert video.caption_lines(tracks[0], t1[k], taus[k]) == [
        "system 1: moon_arm",
        f"g = 1.64 m/s²   t = {t1[k]:.3f} s   τ = {taus[k]:.3f}",
    ]
    assert video.caption_lines(tracks[1], t2[k], taus[k])[1].startswith(f"g = 9.81 m/s²   t = {t2[k]:.3f} s")


# ------------------------------------------------------------------ the command line
@pytest.mark.render
def test_render_refuses_to_overwrite_without_force(runs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    folder = runs["negative"]
    before = (folder / "video.mp4").stat().st_mtime_ns
    assert main(["render", str(folder)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "video.mp4 exists; pass --force" in err
    assert (folder / "video.mp4").stat().st_mtime_ns == before
    small = ["--fps", "5", "--seconds", "1", "--width", "160", "--height", "120", "--keyframes", "1"]
    assert main(["render", str(folder), "--force", *small]) == 0
    assert "video:" in capsys.readouterr().out
    assert imageio_ffmpeg.count_frames_and_secs(str(folder / "video.mp4")) == (5, pytest.approx(1.0))
    assert [p.name for p in folder.glob("keyframe_*.png")] == ["keyframe_000.png"]  # the old ones are gone


def test_render_rejects_a_folder_that_is_not_a_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "report.json").write_text("{}")
    for target in (tmp_path, tmp_path / "missing"):
        assert main(["render", str(target)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1
        assert "RUN_DIR" in err and "a run folder written by 'equiv-bench run'" in err
    assert not (tmp_path / "video.mp4").exists()


def test_render_rejects_odd_sizes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", str(tmp_path), "--width", "321"]) == 2
    assert "--width: got 321; expected an even number" in capsys.readouterr().err


def test_no_opengl_is_one_clear_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("PYOPENGL_PLATFORM", raising=False)
    monkeypatch.setattr(video, "_probe", lambda name: f"simulated: no {name}")
    video.select_backend.cache_clear()
    try:
        with pytest.raises(video.RenderUnavailableError) as info:
            video.select_backend()
    finally:
        video.select_backend.cache_clear()
    msg = str(info.value)
    assert "\n" not in msg
    assert "MUJOCO_GL=egl: simulated: no egl" in msg and "MUJOCO_GL=osmesa: simulated: no osmesa" in msg
    assert "libegl1" in msg and "libgl1-mesa-dri" in msg and "libosmesa6" in msg


# ------------------------------------------------------------------ the cameras
@pytest.mark.parametrize("fixture", ["arm_design", "link_design"])
def test_side_camera_is_placed_in_proportion_to_the_length_scale(fixture: str, request: pytest.FixtureRequest) -> None:
    """Both kinds: the camera (from the model's centre) and the drawn radii scale like the
    system's length, so two equivalent systems are framed, and drawn, identically."""
    design = request.getfixturevalue(fixture)
    models = [build_model(s) for s in (design.system1, design.system2)]
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, video.CAMERA) for m in models]
    assert min(ids) >= 0
    ratio = References.of(design.system2).length / References.of(design.system1).length
    rel = [m.cam_pos[i] - m.stat.center for m, i in zip(models, ids, strict=True)]
    np.testing.assert_allclose(rel[1], ratio * rel[0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(models[1].cam_quat[ids[1]], models[0].cam_quat[ids[0]], atol=1e-12)
    assert models[1].cam_fovy[ids[1]] == models[0].cam_fovy[ids[0]]
    scales = [video.radius_scale(m, i, OPTIONS.min_radius) for m, i in zip(models, ids, strict=True)]
    assert scales[1] == pytest.approx(scales[0], rel=1e-9)
