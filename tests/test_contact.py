"""Tasks with contact (issue 24): the objects of a scene are channels of the verdict, a scene that turns
chaotic at contact is judged by its outcomes, and the shipped push and pick-and-place experiments
with their negative controls."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from conftest import EXPERIMENTS, MODELS

from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.objects import orientation_error
from equiv_bench.experiment.outcomes import compare_outcomes, energy_test
from equiv_bench.experiment.runner import RunResult, run

NAMES = ("box_settle", "box_larger", "box_heavier", "push", "push_friction", "push_slow", "push_slow_friction")


@pytest.fixture(scope="module")
def runs() -> dict[str, RunResult]:
    out = {n: run(load_experiment(EXPERIMENTS / f"arm6_{n}.yaml")) for n in NAMES}
    out |= {n: run(load_experiment(EXPERIMENTS / f"gripper_{n}.yaml")) for n in ("pick_place", "pick_place_heavy")}
    return out


@pytest.mark.parametrize("name", [*(f"arm6_{n}" for n in NAMES), "gripper_pick_place", "gripper_pick_place_heavy"])
def test_shipped_contact_experiments_are_what_they_expect(runs: dict[str, RunResult], name: str) -> None:
    """Every shipped task experiment and negative control meets its expect_equivalent (what `run --check` asserts)."""
    r = runs[name.removeprefix("arm6_").removeprefix("gripper_")]
    assert r.verdict.meets(r.prepared.experiment.expect_equivalent), r.verdict.text


def test_the_box_is_a_channel_and_agrees_to_rounding(runs: dict[str, RunResult]) -> None:
    """The settling box: position, orientation and velocities are channels, each at rounding level; not chaotic."""
    r = runs["box_settle"]
    box = {c for c in r.verdict.channels if c.startswith("box:")}
    assert box == {"box:position", "box:orientation", "box:velocity", "box:angular velocity"}
    assert all(r.verdict.channels[c].relative < 1e-12 for c in box), r.verdict.text
    assert r.chaos is not None and not r.chaos.floor.chaotic
    assert "contact:box" in r.comparison.errors and "contact:arm" in r.comparison.errors  # reported ...
    assert "contact:box" not in r.verdict.channels  # ... not judged


def test_a_larger_box_is_named_and_a_heavier_one_is_not_a_difference(runs: dict[str, RunResult]) -> None:
    """A Moon box 10% larger settles higher: NOT EQUIVALENT on the box's channels alone, the arm's agree; 20% heavier:
    a fall and MuJoCo's soft contact do not depend on mass, so it stays equivalent to rounding."""
    larger, heavier = runs["box_larger"], runs["box_heavier"]
    assert not larger.equivalent
    assert set(larger.verdict.failing) <= {c for c in larger.verdict.channels if c.startswith("box:")}
    assert "box:position" in larger.verdict.failing
    assert larger.verdict.channels["box:position"].relative > 1e-3
    assert "box position differs" in larger.verdict.text and "geom 'box_geom' size[0] +10.00%" in larger.verdict.text
    # the box is part of the motion: "the motion agrees, the torques differ" is not what happened
    assert not larger.verdict.motion_equivalent and larger.verdict.meets("motion") is False
    assert heavier.equivalent, heavier.verdict.text
    assert max(v.relative for v in heavier.verdict.channels.values()) < 1e-12


def test_the_falling_box_follows_the_discrete_free_fall_and_rests_on_its_weight(runs: dict[str, RunResult]) -> None:
    """Closed forms: before it lands, the box's height is semi-implicit Euler's free fall exactly,
    z_n = z_0 - g h^2 n (n + 1) / 2 (1e-12 m); at rest the floor carries its weight m g (1e-6)."""
    traj = runs["box_settle"].trajectories["system1"]
    h, g, z0 = traj.timestep, 9.81, 0.06
    z = traj.qpos[:, 8]
    n = np.rint(traj.t / h)
    airborne = (z0 - g * h**2 * n * (n + 1) / 2) > 0.0505  # well above the landing at z = 0.05
    assert airborne.sum() > 20
    assert np.max(np.abs(z[airborne] - (z0 - g * h**2 * n[airborne] * (n[airborne] + 1) / 2))) < 1e-12
    assert traj.contact is not None
    assert traj.contact[-1, 0, 2] == pytest.approx(1.0 * g, rel=1e-6)  # the box's contact force, upwards


def test_the_push_turns_chaotic_at_contact_and_its_outcomes_agree(runs: dict[str, RunResult]) -> None:
    """The correct Moon copy of the push: rounding alone spreads past the tolerance after the first touch, the
    verdict says so and when, judges the window before it, and the outcomes agree (p >= alpha)."""
    r = runs["push"]
    chaos = r.chaos
    assert chaos is not None and chaos.floor.chaotic and chaos.test is not None
    assert chaos.floor.first_contact is not None and chaos.floor.first_contact < chaos.floor.onset  # type: ignore[operator]
    assert max(chaos.floor.worst.values()) > 1e-6, "the floor must really spread"
    assert r.equivalent, r.verdict.text
    assert chaos.test.p_value is not None and chaos.test.p_value >= chaos.test.alpha
    assert f"chaotic after first contact at tau = {chaos.floor.first_contact:.3g}" in r.verdict.text
    assert f"outcomes agree, p = {chaos.test.p_value:.2g}" in r.verdict.text
    assert all(v.passed for v in r.verdict.channels.values())


def test_a_slow_push_is_not_chaotic_and_agrees_to_rounding(runs: dict[str, RunResult]) -> None:
    """The same push in 1 s instead of 0.3 s carries the box 0.8 m and amplifies no rounding past the tolerance: every
    channel at rounding, no outcome test; with 20% more friction on the Moon box the box's channels name it."""
    r = runs["push_slow"]
    moved = r.trajectories["system1"].qpos[-1, 6:8] - r.trajectories["system1"].qpos[0, 6:8]
    assert np.linalg.norm(moved) > 0.5 and r.chaos is not None and not r.chaos.floor.chaotic and r.chaos.test is None
    assert r.chaos.floor.first_contact is not None  # the arm does touch the box
    assert r.equivalent and max(v.relative for v in r.verdict.channels.values()) < 1e-11, r.verdict.text
    neg = runs["push_slow_friction"]
    assert not neg.equivalent and "box:position" in neg.verdict.failing and "friction[0] +20.00%" in neg.verdict.text


def test_more_friction_fails_on_outcomes(runs: dict[str, RunResult]) -> None:
    """Negative control: the Moon box's friction 20% higher: its outcomes differ (p < alpha), the field named."""
    r = runs["push_friction"]
    assert r.chaos is not None and r.chaos.test is not None
    assert not r.chaos.test.agree and r.chaos.test.p_value is not None and r.chaos.test.p_value < r.chaos.test.alpha
    assert not r.equivalent
    assert "the outcomes differ" in r.verdict.text and "geom 'box_geom' friction[0] +20.00%" in r.verdict.text


def test_pick_and_place_carries_the_box_and_is_equivalent(runs: dict[str, RunResult]) -> None:
    """The gripper lifts the box (above 6 cm), carries it and puts it down elsewhere, and the Moon copy agrees to
    rounding on every channel, the box's included; 50% heavier, the box and the arm's torques are named."""
    r = runs["pick_place"]
    z = r.trajectories["system1"].qpos[:, 7]
    xy = r.trajectories["system1"].qpos[[0, -1], 5:7]
    assert z.max() > 0.06 and np.linalg.norm(xy[1] - xy[0]) > 0.3
    assert r.equivalent and max(v.relative for v in r.verdict.channels.values()) < 1e-10, r.verdict.text
    heavy = runs["pick_place_heavy"]
    assert not heavy.equivalent and "box:position" in heavy.verdict.failing and "body 'box' mass +50.00%" in heavy.verdict.text


def test_orientation_error_is_the_angle_between_the_rotations() -> None:
    """Closed form: rotations by a and b about one axis are |a - b| apart, also for a difference of 1e-12 rad."""
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    for a, b in ((0.3, 1.1), (2.0, 2.0 + 1e-12), (-3.0, 3.0)):
        q1 = np.array([[math.cos(a / 2), *(math.sin(a / 2) * axis)]])
        q2 = np.array([[math.cos(b / 2), *(math.sin(b / 2) * axis)]])
        expected = min(abs(a - b), 2 * math.pi - abs(a - b))
        assert orientation_error(q1, q2)[0] == pytest.approx(expected, rel=1e-9, abs=1e-15)


def test_the_energy_test_tells_shifted_samples_from_equal_ones() -> None:
    """Exact over every split for 8 + 8: a shift of 3 sigma gets the smallest p, 2 / C(16, 8) (a split and its swap
    have one energy distance); equal distributions a
    p-value near uniform (6 + 6 runs: rejected at 0.05 in about 5% of 200 pairs)."""
    rng = np.random.default_rng(3)
    assert energy_test(rng.normal(size=(8, 2)), 3 + rng.normal(size=(8, 2))) == pytest.approx(2 / math.comb(16, 8))
    ps = np.array([energy_test(rng.normal(size=(6, 2)), rng.normal(size=(6, 2))) for _ in range(200)])  # exact, 924 splits
    assert 0.01 < np.mean(ps < 0.05) < 0.11


def test_the_energy_test_is_scipys_permutation_test() -> None:
    """The exact p-value equals scipy.stats.permutation_test's over the rows' indices (6 + 5 runs, 462 splits)."""
    from scipy.stats import permutation_test

    rng = np.random.default_rng(7)
    x, y = rng.normal(size=(6, 3)), 0.7 + rng.normal(size=(5, 3))
    pooled = np.vstack([x, y])
    dist = np.linalg.norm(pooled[:, None] - pooled[None], axis=-1)

    def mean(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return dist[p[..., :, None], q[..., None, :]].mean(axis=(-1, -2))

    def energy(ix: np.ndarray, iy: np.ndarray, axis: int = -1) -> np.ndarray:
        a, b = ix.astype(int), iy.astype(int)
        return 2 * mean(a, b) - mean(a, a) - mean(b, b)

    ref = permutation_test((np.arange(6.0), np.arange(6.0, 11.0)), energy, permutation_type="independent", vectorized=True,
                           n_resamples=10_000, alternative="greater")  # fmt: skip
    assert energy_test(x, y) == pytest.approx(ref.pvalue, rel=1e-12)


def test_outcomes_that_do_not_spread_are_judged_by_the_tolerance() -> None:
    """An outcome the same in every run of each ensemble is not handed to the test (whose p would be minimal for any
    offset): within the tolerance it agrees, beyond it it differs, named."""
    ys = np.random.default_rng(0).normal(size=8)
    first = [{"x": 1.0, "y": float(v)} for v in ys]
    same = [{"x": 1.0 + 1e-13, "y": float(v)} for v in ys[::-1]]
    off = [{"x": 1.0 + 1e-6, "y": float(v)} for v in ys[::-1]]
    ok = compare_outcomes(first, same, 1e-9, 0.01)
    assert ok.random == ("y",) and ok.agree
    bad = compare_outcomes(first, off, 1e-9, 0.01)
    assert not bad.agree and set(bad.fixed_differing) == {"x"}


def test_a_scene_without_objects_measures_no_floor() -> None:
    """The arm alone (every joint controlled): no object channels and no ensemble (the existing experiments cost the same)."""
    r = run(load_experiment(EXPERIMENTS / "arm6_servo.yaml"))
    assert r.chaos is None and set(r.verdict.channels) == {"q", "qd", "torque"}
    assert mujoco.MjModel.from_xml_path(str(MODELS / "arm6_box.xml")).njnt == 7


def test_a_model_whose_geoms_are_all_hidden_is_filmed(tmp_path) -> None:
    """Every geom of models/arm6_box.xml moved to group 3 (MuJoCo's convention for collision geometry, hidden by
    default): the video shows the arm and the box anyway (their geoms brought to group 0 on film), not "nothing to film"."""
    from equiv_bench.output import framing, video

    try:
        video.select_backend()
    except video.RenderUnavailableError as exc:
        pytest.skip(f"render tests need an OpenGL context: {exc}")
    text = (MODELS / "arm6_box.xml").read_text().replace("<geom ", '<geom group="3" ')
    (tmp_path / "hidden.xml").write_text(text)
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "hidden.xml"))
    assert np.all(model.geom_group == 3)
    moving = model.geom_bodyid > 0
    assert framing.film_every_body(model) == int(moving.sum())
    assert np.all(model.geom_group[moving] == 0) and np.all(model.geom_group[~moving] == 3)
    exp = (EXPERIMENTS / "arm6_box_settle.yaml").read_text().replace("../models/arm6_box.xml", "hidden.xml").replace("{system1: 2 s}", "{system1: 0.3 s}")
    (tmp_path / "hidden.yaml").write_text(exp.replace("duration: {system1: 1 s}", "duration: {system1: 0.2 s}"))
    result = run(load_experiment(tmp_path / "hidden.yaml"))
    options = video.VideoOptions(fps=10, seconds=0.5, width=320, height=180, keyframes=2, progress=False)
    (tmp_path / "out").mkdir()
    res = video.render_result(result, tmp_path / "out", options)
    frame = np.asarray(__import__("imageio").v2.imread(res.keyframes[0]))
    assert frame.std() > 5, "the key frame must show something"


def test_scale_warns_where_the_model_sets_what_cannot_scale_exactly(tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    """`equiv-bench scale` of the contact scene: its solver tolerance (1e-8, a stopping test in its own units) is
    warned, and a torsional friction that the length scale takes below MuJoCo's floor 1e-5; the file is still written.
    With tolerance 0 and friction at 0 or well above the floor, nothing is warned."""
    from equiv_bench.cli import main

    text = (MODELS / "arm6_box.xml").read_text()
    (tmp_path / "box.xml").write_text(text.replace('friction="0.6 0.005 0.0001" rgba="0.2 0.5', 'friction="0.6 0.005 0.00001" rgba="0.2 0.5'))
    assert main(["scale", str(tmp_path / "box.xml"), "-o", str(tmp_path / "small.xml"), "--gravity", "1.62 m/s^2", "--length", "0.5", "--mass", "1"]) == 0
    err = capsys.readouterr().err
    assert "option tolerance 1e-08" in err and "geom 'box_geom' friction 1e-05" in err and (tmp_path / "small.xml").is_file()
    clean = text.replace('<option timestep="0.001"', '<option tolerance="0" timestep="0.001"')
    (tmp_path / "clean.xml").write_text(clean)
    assert main(["scale", str(tmp_path / "clean.xml"), "-o", str(tmp_path / "moon.xml"), "--gravity", "1.62 m/s^2", "--length", "2", "--mass", "8"]) == 0
    assert "warning" not in capsys.readouterr().err


def test_check_scaled_takes_its_rounding_floor_from_an_ensemble() -> None:
    """check-scaled on the push (keyframe 'push', the sweep as servo controls): six copies of the Earth scene started
    1e-14 away spread far past the tolerance after contact; the correct Moon copy stays within that floor (sensitive
    dynamics, not a bad scale), and the floor enters the rounding estimate."""
    from equiv_bench.experiment.reference import JointReference
    from equiv_bench.mjcf import check_scaled, load_spec, model_gravity, resolve_factors, scale_spec, spec_actuator_units

    spec = load_spec(MODELS / "arm6_box.xml")
    m1 = spec.copy().compile()
    f = resolve_factors(length=2, mass=8, time=None, gravity=1.62, model_gravity=model_gravity(spec), source="test", key="scale")
    s2 = spec.copy()
    scale_spec(s2, f, source="test", compiled=m1)
    m2 = s2.compile()
    m1.opt.tolerance = m2.opt.tolerance = 0.0
    start = np.array([-1.1, -0.259, 1.174, -0.915, 0, np.pi / 2])
    ref = JointReference(start, start + np.array([2.3, 0, 0, 0, 0, 0]), 0.3)
    u = np.array([ref.target(k * m1.opt.timestep, 1.0).q for k in range(2000)])
    r = check_scaled(m1, m2, spec_actuator_units(spec), f, steps=2000, key=1, controls=u)
    assert r.ensemble == 6 and r.floor is not None and float(np.max(r.floor)) > 1e-6 > r.tol
    assert r.max_contacts > 0 and not r.equivalent and r.sensitive, r.explanation()
    assert np.all(r.rounding >= np.maximum.accumulate(r.floor))  # type: ignore[operator]
    assert "6 perturbations of it by 1e-14 spread by up to" in r.explanation()
