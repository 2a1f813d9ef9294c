"""Throughput of a 200-sample tolerance sweep against mujoco.rollout's open-loop throughput.

Run: ``.venv/bin/python benchmarks/sweep_throughput.py`` (about a minute on 2 cores; check
``uptime`` first: the figures are only meaningful on an otherwise idle machine). Measures, on
the Earth arm of ``experiments/rigid_arm_pd_tolerances.yaml`` and ``os.cpu_count()`` threads:

(a) ``mujoco.rollout`` open loop: the same number of arms and steps, one call, no control
    (the ceiling: pure C stepping, nothing built or compared);
(b) the sweep, local default (native PD actuators, rollout in this process on every core):
    steps / wall time of the sample runs, including building every sampled model and
    measuring its deviation;
(c) the same sweep on a process pool (one thread per chunk);
(d) the same sweep on one thread (serial);
(e) for reference, the sliding-mode law (a Python-loop controller) swept on the process pool
    with the same tolerances (fewer samples: it is much slower);
(f) for reference, ``mujoco.batch``: the same 200 sampled models (the runner's: motors,
    the model's integrator) with the PD law vectorised in numpy between single steps, on every core
    (the alternative to the native path; checked against the Python loop).

Each figure is the best of ``--repeat`` runs. Prints a Markdown table (docs/tolerances.md
quotes it) with the machine, the versions and the date.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from equiv_bench.experiment.compare import References, nondimensionalize  # noqa: E402
from equiv_bench.experiment.files import load_experiment  # noqa: E402
from equiv_bench.experiment.runner import prepare, simulate_side  # noqa: E402
from equiv_bench.models import build_spec  # noqa: E402
from equiv_bench.models.timestep import disable_autoreset  # noqa: E402
from equiv_bench.tolerances.executors import cpu_count  # noqa: E402
from equiv_bench.tolerances.sweep import RunContext, as_built, draw_values, side_for, sweep, tolerance_specs  # noqa: E402

EXPERIMENT = ROOT / "experiments" / "rigid_arm_pd_tolerances.yaml"
SLIDING = ROOT / "experiments" / "rigid_arm_sliding_mode.yaml"


def open_loop(samples: int, threads: int) -> tuple[float, int]:
    """Steps per second of mujoco.rollout on ``samples`` copies of the nominal Earth arm, open loop."""
    prepared = prepare(load_experiment(EXPERIMENT))
    side = prepared.sides["system2"]
    model = mujoco.MjModel.from_xml_string(side.xml)
    model.opt.timestep = side.timestep
    nstep = round(side.duration / side.timestep)
    data = mujoco.MjData(model)
    data.qpos[: side.nominal.n_joints] = prepared.reference.start
    mujoco.mj_forward(model, data)
    x0 = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(model, data, x0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = np.zeros((1, 1, model.nu))
    with mujoco.rollout.Rollout(nthread=threads if threads > 1 else 0) as pool:
        datas = [mujoco.MjData(model) for _ in range(threads)]
        start = time.perf_counter()
        pool.rollout([model] * samples, datas, x0[None], control, nstep=nstep)
        wall = time.perf_counter() - start
    return samples * nstep / wall, nstep


def batch_pd(samples: int, threads: int) -> tuple[float, float]:
    """Steps per second of mujoco.batch with a numpy PD law, and its max |q| difference from the Python loop."""
    exp = load_experiment(EXPERIMENT)
    prepared = prepare(exp)
    side = prepared.sides["system2"]
    n = side.nominal.n_joints
    params = tolerance_specs(exp, side.plant)
    values = draw_values(params, samples, exp.tolerances.seed)  # type: ignore[union-attr]
    plants = [as_built(side.plant, side.nominal, {p.name: float(v) for p, v in zip(params, row, strict=True)}) for row in values]
    nstep = round(side.duration / side.timestep)
    kp, kd, goal = side.gains["Kp"], side.gains["Kd"], prepared.reference.goal
    start = time.perf_counter()
    models = []
    for plant in plants:
        m = build_spec(plant).compile()
        m.opt.timestep = side.timestep
        disable_autoreset(m)
        models.append(m)
    batch = mujoco.batch.Batch(models[0], nsim=samples, nthread=threads)
    batch.set_models(models)
    qpos, qvel, ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
    qpos[:, :n] = prepared.reference.start
    batch.forward()
    q_log = []
    for k in range(nstep):
        if k % side.log_stride == 0:
            q_log.append(qpos[:, :n].copy())
        ctrl[:, :n] = kp * (goal - qpos[:, :n]) + kd * (0.0 - qvel[:, :n])
        batch.step()
    q_log.append(qpos[:, :n].copy())
    wall = time.perf_counter() - start
    ref = nondimensionalize(
        simulate_side(prepared, side_for(RunContext(prepared, "system2", False), plants[0]), loop="python"), References.of(side.nominal)
    )["q"]
    return samples * nstep / wall, float(np.max(np.abs(np.stack(q_log)[:, 0] - ref)))


def sliding_mode_experiment(folder: Path) -> Path:
    """The sliding-mode experiment with the PD experiment's tolerances."""
    data = yaml.safe_load(SLIDING.read_text())
    data["system1"] = str(SLIDING.parent / data["system1"])
    data["system2"] = {"design": str(SLIDING.parent / data["system2"]["design"])}
    data["tolerances"] = yaml.safe_load(EXPERIMENT.read_text())["tolerances"]
    data["tolerance"] = 1e-3
    path = folder / "rigid_arm_sliding_mode_tolerances.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def best(fn, repeat: int):  # type: ignore[no-untyped-def]
    results = [fn() for _ in range(repeat)]
    return max(results, key=lambda r: r[0])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--sliding-samples", type=int, default=20)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    threads = cpu_count()
    load_before = os.getloadavg()
    exp = load_experiment(EXPERIMENT)

    ol, nstep = best(lambda: open_loop(args.samples, threads), args.repeat)

    def run(kind: str, e=exp, n=args.samples):  # type: ignore[no-untyped-def]
        r = sweep(e, samples=n, executor=kind, progress=False)
        return r.throughput, r

    local, r_local = best(lambda: run("local"), args.repeat)
    process, r_process = best(lambda: run("process"), args.repeat)
    serial, r_serial = best(lambda: run("serial"), 1)
    assert np.array_equal(r_local.deviation, r_process.deviation) and np.array_equal(r_local.deviation, r_serial.deviation)

    prepared = prepare(exp)
    start = time.perf_counter()
    traj = simulate_side(prepared, prepared.sides["system2"], loop="python")
    loop_us = (time.perf_counter() - start) / traj.steps * 1e6

    batch, batch_err = best(lambda: batch_pd(args.samples, threads), 1)

    with tempfile.TemporaryDirectory() as tmp:
        sm_exp = load_experiment(sliding_mode_experiment(Path(tmp)))
        sliding, r_sliding = best(lambda: run("process", sm_exp, args.sliding_samples), 1)
    load_after = os.getloadavg()

    print(f"# sweep throughput, {time.strftime('%Y-%m-%d %H:%M %Z')}")
    print()
    print(
        f"Machine: {threads} CPUs (os.cpu_count), {platform.machine()}, Python {platform.python_version()}, "
        f"mujoco {mujoco.__version__}, numpy {np.__version__}; load average {load_before[0]:.2f} before, {load_after[0]:.2f} after."
    )
    print(
        f"Model: the Earth arm of {EXPERIMENT.name}, {nstep} steps of {prepared.sides['system2'].timestep * 1e6:.1f} us per run; "
        f"{args.samples} samples; {threads} threads; best of {args.repeat}."
    )
    print()
    print("| what | path | executor | steps/s | core-us per step | vs open-loop rollout |")
    print("|---|---|---|---:|---:|---:|")
    rows = [
        ("(a) mujoco.rollout, open loop, nominal model", "C loop", f"{threads} rollout threads", ol),
        ("(b) PD sweep, local default", r_local.path, r_local.executor, local),
        ("(c) PD sweep, process pool", r_process.path, r_process.executor, process),
        ("(d) PD sweep, serial", r_serial.path, r_serial.executor, serial),
        (f"(e) sliding-mode sweep ({args.sliding_samples} samples)", r_sliding.path, r_sliding.executor, sliding),
        ("(f) mujoco.batch, numpy PD between steps", "batch (not used)", f"{threads} batch threads", batch),
    ]
    for what, path, executor, sps in rows:
        print(f"| {what} | {path} | {executor} | {sps:,.0f} | {threads * 1e6 / sps:.2f} | {sps / ol:.0%} |")
    print()
    print(f"Python loop (runner.simulate_side(loop='python'), PD, one run, one thread): {loop_us:.2f} us per step.")
    print(f"Yield of the {args.samples}-sample PD sweep: {r_local.yield_fraction:.1%} within {exp.tolerance:g} rad.")
    print("The local, process-pool and serial sweeps gave bit-identical deviations.")
    print(f"mujoco.batch against the Python loop (sample 0): max |q difference| {batch_err:.1e} rad.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
