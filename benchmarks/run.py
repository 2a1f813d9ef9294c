"""Closed-loop cost of the testbench against a hand-written MuJoCo loop and raw stepping (issue 8).

Run: ``.venv/bin/python benchmarks/run.py`` (about four minutes; ``--quick`` for a
smoke run of a few seconds). Prints, as Markdown (docs/benchmarks.md quotes it), all measured in
this one run:

1. the cost table: for each experiment, microseconds per physics step of
   (a) MuJoCo's C loop ``mj_step(m, d, nstep=n)`` with constant (zero) control,
   (b) the shortest hand-written Python loop that applies the same controller at the same rate,
   (c) the testbench's own run of the same system (:func:`equiv_bench.experiment.runner.simulate_side`:
       compile the MJCF, build the controller, simulate and log; no plots, no video),
   the ratios (c)/(b) and (c)/(a), the loop (c) used (native PD or python), (c) again with
   logging reduced to the first and last rows, (c) as it ran before the second round of work
   (the law in Python; rows between the samples of a hold), whether (b) and (c) end in the same
   state, and for the flexible link the first-frequency error against the analytic hub-beam
   value and the wall time of (c) per simulated second;
2. the models' integrator: Euler against implicitfast, cost and final state;
3. the cost of one logged row;
4. scaling: ``simulate_side`` against duration (rigid arm) and against the segment count
   (flexible link), and the rule that predicts a run's time from them.

Every timing is wall time (``time.perf_counter``), the minimum over interleaved rounds (a, b,
c, ... in turn, so a busy machine slows all alike): for the cost table at least ``--repeat``
rounds (default 7), more while a row has used less than ``--budget`` seconds (default 8), at
most 15; for the other tables at least 3 rounds, more within 2 s. The load average is printed
before and after.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import mujoco
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from flexible_convergence import markdown, measure  # noqa: E402

from equiv_bench.experiment.files import Duration, Experiment, Simulation, SystemRef, TimestepTau, load_experiment  # noqa: E402
from equiv_bench.experiment.runner import Prepared, SideSetup, apply_integrator, log_stride, native_pd_reason, prepare, run, simulate_side  # noqa: E402
from equiv_bench.models.timestep import disable_autoreset  # noqa: E402
from equiv_bench.similitude.system import load_system  # noqa: E402

EXPERIMENTS = ROOT / "experiments"
EARTH_LINK = EXPERIMENTS / "systems" / "flexible_link_earth.yaml"


# ------------------------------------------------------------------ the experiments
def rigid_sliding_mode() -> Experiment:
    """Paper Sec. VI.A as shipped: sliding mode every physics step, 5 Earth seconds."""
    return load_experiment(EXPERIMENTS / "rigid_arm_sliding_mode.yaml")


def rigid_pd() -> Experiment:
    """``rigid_arm_pid.yaml`` with a PD law (the PID's Kp and Kd) applied every physics step."""
    exp = load_experiment(EXPERIMENTS / "rigid_arm_pid.yaml")
    ctrl = exp.controller.model_copy(update={"kind": "pd", "gains": {"Kp": "20000 N*m/rad", "Kd": "12000 N*m*s/rad"}, "period": None})
    return exp.model_copy(update={"name": "rigid_arm_pd", "controller": ctrl})


def rigid_pid_zoh() -> Experiment:
    """``rigid_arm_pid.yaml`` as shipped: PID with a zero-order hold every 10 physics steps."""
    return load_experiment(EXPERIMENTS / "rigid_arm_pid.yaml")


def link_system_file(segments: int, folder: Path, discretisation: str = "uniform") -> Path:
    """The Earth link's system file with ``options: {discretisation: ..., segments: N}``, written to ``folder``.

    Uniform by default: the tables of docs/benchmarks.md measure the uniform chain's cost against N.
    """
    path = folder / f"flexible_link_earth_{discretisation}_{segments}.yaml"
    if not path.exists():
        data = yaml.safe_load(EARTH_LINK.read_text())
        data["options"] = dict(data.get("options") or {}) | {"discretisation": discretisation, "segments": segments}
        path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def flexible_pd(segments: int, seconds: float, folder: Path, period: float | None = None) -> Experiment:
    """``flexible_link_pd.yaml`` on the Earth link with ``segments`` segments (both sides), ``seconds`` long.

    With ``period`` (Earth seconds; Omega = 1 so it is also tau) the PD law runs with a zero-order
    hold at that period, and the step is the largest ``period / k`` not above the model's default.
    """
    exp = load_experiment(EXPERIMENTS / "flexible_link_pd.yaml")
    ref = SystemRef(file=str(link_system_file(segments, folder)))
    update: dict[str, object] = {"system1": ref, "system2": ref, "duration": Duration(system1=f"{seconds!r} s")}
    if period is not None:
        default_h = prepare(exp.model_copy(update=update)).sides["system1"].timestep
        k = int(np.ceil(period / default_h * (1 - 1e-12)))
        update["controller"] = exp.controller.model_copy(update={"period": Duration(tau=period)})
        update["simulation"] = Simulation(timestep=TimestepTau(tau=period / k))
    return exp.model_copy(update=update)


# ------------------------------------------------------------------ (a), (b), (c)
def plant(side: SideSetup) -> mujoco.MjModel:
    """The side's plant model, set up as :func:`simulate_side` sets it up."""
    model = mujoco.MjModel.from_xml_string(side.xml)
    model.opt.timestep = side.timestep
    apply_integrator(model, side.integrator)
    disable_autoreset(model)
    return model


def start_data(model: mujoco.MjModel, prepared: Prepared) -> mujoco.MjData:
    d = mujoco.MjData(model)
    d.qpos[: len(prepared.reference.start)] = prepared.reference.start
    mujoco.mj_forward(model, d)
    return d


def steps_of(side: SideSetup) -> int:
    return round(side.duration / side.timestep)


def raw_c_loop(
    prepared: Prepared, side: SideSetup, integrator: mujoco.mjtIntegrator | None = None, torque: float = 0.0
) -> tuple[float, np.ndarray]:
    """(a) ``mj_step(m, d, nstep=n)`` with a constant control (zero unless ``torque``): the physics
    alone; optionally with another ``integrator``. Returns the wall time and the final ``qpos, qvel``."""
    model = plant(side)
    if integrator is not None:
        model.opt.integrator = integrator
    d = start_data(model, prepared)
    d.ctrl[:] = torque
    n_steps = steps_of(side)
    start = time.perf_counter()
    mujoco.mj_step(model, d, nstep=n_steps)
    return time.perf_counter() - start, np.concatenate([d.qpos, d.qvel])


def hand_pd(model: mujoco.MjModel, d: mujoco.MjData, prepared: Prepared, side: SideSetup, n_steps: int, design: mujoco.MjModel) -> None:
    """PD ``Kp (q_ref - q) - Kd qd`` to a set-point, every ``sample_steps`` physics steps."""
    n = len(prepared.reference.goal)
    Kp, Kd, goal = side.gains["Kp"], side.gains["Kd"], prepared.reference.goal
    q, qd, ctrl = d.qpos[:n], d.qvel[:n], d.ctrl[:n]
    step, k = mujoco.mj_step, side.sample_steps
    if k == 1:
        for _ in range(n_steps):
            ctrl[:] = Kp * (goal - q) - Kd * qd
            step(model, d)
    else:
        for _ in range(n_steps // k):
            ctrl[:] = Kp * (goal - q) - Kd * qd
            step(model, d, nstep=k)
        step(model, d, nstep=n_steps % k)


def hand_pid(model: mujoco.MjModel, d: mujoco.MjData, prepared: Prepared, side: SideSetup, n_steps: int, design: mujoco.MjModel) -> None:
    """PID (rectangle-rule integral) to a set-point, every ``sample_steps`` physics steps."""
    n = len(prepared.reference.goal)
    Kp, Ki, Kd, goal = side.gains["Kp"], side.gains["Ki"], side.gains["Kd"], prepared.reference.goal
    q, qd, ctrl = d.qpos[:n], d.qvel[:n], d.ctrl[:n]
    k = side.sample_steps
    dt = k * model.opt.timestep
    integral = np.zeros(n)
    for _ in range(n_steps // k):
        e = goal - q
        integral += e * dt
        ctrl[:] = Kp * e + Ki * integral - Kd * qd
        mujoco.mj_step(model, d, nstep=k)
    if n_steps % k:
        mujoco.mj_step(model, d, nstep=n_steps % k)


def hand_sliding_mode(
    model: mujoco.MjModel, d: mujoco.MjData, prepared: Prepared, side: SideSetup, n_steps: int, design: mujoco.MjModel
) -> None:
    """Sliding mode to a set-point: ``M`` and the bias forces from the design model every step."""
    n = len(prepared.reference.goal)
    lam, K, Delta, goal = side.gains["lambda"], side.gains["K"], side.gains["Delta"], prepared.reference.goal
    dd = mujoco.MjData(design)
    M = np.zeros((design.nv, design.nv))
    q, qd, ctrl = d.qpos[:n], d.qvel[:n], d.ctrl[:n]
    dq, dqd = dd.qpos[:n], dd.qvel[:n]
    Mn = M[:n, :n]
    step, forward, fullM = mujoco.mj_step, mujoco.mj_forward, mujoco.mj_fullM
    minimum, maximum = np.minimum, np.maximum
    for _ in range(n_steps):
        dq[:] = q
        dqd[:] = qd
        forward(design, dd)
        fullM(design, dd, M)
        acc = -lam * qd - K * minimum(maximum((lam * (q - goal) + qd) / Delta, -1.0), 1.0)
        ctrl[:] = (dd.qfrc_bias - dd.qfrc_passive)[:n] + Mn @ acc
        step(model, d)


HAND: dict[str, Callable[..., None]] = {"pd": hand_pd, "pid": hand_pid, "sliding_mode": hand_sliding_mode}


def hand_loop(prepared: Prepared, side: SideSetup) -> tuple[float, np.ndarray]:
    """(b) the hand-written loop; the clock covers only the loop (models and data made before)."""
    model = plant(side)
    d = start_data(model, prepared)
    design = mujoco.MjModel.from_xml_string(side.design_xml)
    law = HAND[prepared.experiment.controller.kind]
    n_steps = steps_of(side)
    start = time.perf_counter()
    law(model, d, prepared, side, n_steps, design)
    return time.perf_counter() - start, d.qpos.copy()


def testbench(prepared: Prepared, side: SideSetup, loop: str | None = None) -> tuple[float, np.ndarray]:
    """(c) the testbench's own run of one system: ``simulate_side`` (compile, controller, loop, logs)."""
    start = time.perf_counter()
    traj = simulate_side(prepared, side, loop=loop)
    return time.perf_counter() - start, traj.qpos[-1].copy()


# ------------------------------------------------------------------ the table
@dataclasses.dataclass
class Row:
    label: str
    exp: Experiment
    side: str = "system1"
    segments: int | None = None


@dataclasses.dataclass(frozen=True)
class Rounds:
    """How often to repeat a measurement: at least ``minimum`` rounds, more until ``budget`` s are used."""

    minimum: int = 3
    budget: float = 4.0
    maximum: int = 15


def timed_min(fns: dict[str, Callable[[], tuple[float, np.ndarray]]], rounds: Rounds) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """Minimum wall time of each function over interleaved rounds, and its last final state."""
    best = dict.fromkeys(fns, np.inf)
    final = {}
    start, done = time.perf_counter(), 0
    while done < rounds.minimum or (done < rounds.maximum and time.perf_counter() - start < rounds.budget):
        for name, fn in fns.items():
            wall, state = fn()
            best[name] = min(best[name], wall)
            final[name] = state
        done += 1
    return best, final


def quiet(side: SideSetup) -> SideSetup:
    """The side with logging reduced to its first and final rows."""
    return dataclasses.replace(side, log_stride=steps_of(side) + 1)


def cost_table(rows: list[Row], rounds: Rounds) -> tuple[list[str], list[list[str]]]:
    out = []
    for row in rows:
        prepared = prepare(row.exp)
        side = prepared.sides[row.side]
        n_steps = steps_of(side)
        native = native_pd_reason(prepared, side) is None
        fns = {
            "a": partial(raw_c_loop, prepared, side),
            "b": partial(hand_loop, prepared, side),
            "c": partial(testbench, prepared, side),
            "c0": partial(testbench, prepared, quiet(side)),
        }
        if native:  # the law in Python, as every law ran before the native path
            fns["before"] = partial(testbench, prepared, side, "python")
        elif side.sample_steps > 1:  # rows between the samples too, as before they fell on the sample instants
            between = log_stride(n_steps, 1, row.exp.simulation.log_samples)  # the plain stride, as if there were no hold
            fns["before"] = partial(testbench, prepared, dataclasses.replace(side, log_stride=between))
        best, final = timed_min(fns, rounds)
        us = {k: v / n_steps * 1e6 for k, v in best.items()}
        diff = float(np.max(np.abs(final["b"] - final["c"])))
        same = "identical" if diff == 0 else f"{diff:.1e} rad"
        before = f"{us['before']:.2f} ({us['before'] / us['b']:.2f})" if "before" in us else "(the same)"
        err = f"{measure(load_system(Path(row.exp.system1.file or '')), row.segments)['err1']:+.3%}" if row.segments else ""
        if side.sample_steps == 1:
            rate = "every step"
        else:
            rate = f"every {side.sample_steps} steps ({side.sample_steps * side.timestep * 1e3:.4g} ms)"
        out.append(
            [
                row.label,
                rate,
                "native PD" if native else "python",
                f"{side.timestep * 1e6:.4g}",
                f"{n_steps} / {side.log_stride}",
                f"{us['a']:.2f}",
                f"{us['b']:.2f}",
                f"{us['c']:.2f}",
                f"**{us['c'] / us['b']:.2f}**",
                f"{us['c'] / us['a']:.2f}",
                f"{us['c0']:.2f} ({us['c0'] / us['b']:.2f})",
                before,
                same,
                err,
                f"{best['c'] / side.duration:.3f}",
            ]
        )
        print(
            f"  {row.label}: (a) {us['a']:.2f}, (b) {us['b']:.2f}, (c) {us['c']:.2f}, (c) two rows logged {us['c0']:.2f} us/step",
            file=sys.stderr,
            flush=True,
        )
    headers = [
        "experiment (system timed)",
        "control rate",
        "(c) loop",
        "step h (us)",
        "steps / log stride",
        "(a) C loop",
        "(b) hand loop",
        "(c) testbench",
        "(c)/(b)",
        "(c)/(a)",
        "(c) logging first and last row only (/(b))",
        "(c) law in Python (native rows) / rows also between samples (held rows) (/(b))",
        "(b), (c) final state",
        "omega_1 error",
        "(c) wall s per simulated s",
    ]
    return headers, out


# ------------------------------------------------------------------ the integrator
def integrator_table(rows: list[Row], rounds: Rounds) -> None:
    """(a) with the models' Euler against implicitfast, and whether the two end in the same state."""
    out, seen = [], set()
    for row in rows:
        prepared = prepare(row.exp)
        side = prepared.sides[row.side]
        key = (row.label.split(",")[0], row.segments)
        if key in seen or side.integrator != "model":
            continue
        seen.add(key)
        n_steps = steps_of(side)
        model = plant(side)
        torque = 0.01 * float(model.body_mass.sum() * model.stat.extent * 9.81)  # of the weight's order, so the arm moves
        best, final = timed_min(
            {
                "euler": partial(raw_c_loop, prepared, side, mujoco.mjtIntegrator.mjINT_EULER, torque),
                "fast": partial(raw_c_loop, prepared, side, mujoco.mjtIntegrator.mjINT_IMPLICITFAST, torque),
            },
            rounds,
        )
        us = {k: v / n_steps * 1e6 for k, v in best.items()}
        same = (
            "identical"
            if np.array_equal(final["euler"], final["fast"])
            else f"differ by {np.abs(final['euler'] - final['fast']).max():.1e}"
        )
        name = row.label.split(",")[0] + (f", N = {row.segments}" if row.segments else "")
        out.append([name, str(n_steps), f"{us['fast']:.2f}", f"{us['euler']:.2f}", f"{us['euler'] / us['fast'] - 1:+.0%}", same])
    print("## The models' integrator: Euler against implicitfast, (a) C loop with a constant torque\n")
    print(markdown(["model", "steps", "implicitfast us/step", "Euler us/step", "change", "final qpos, qvel"], out))
    print()


# ------------------------------------------------------------------ logging, scaling
def lstsq(columns: list[list[float]], y: list[float]) -> np.ndarray:
    """Least-squares coefficients of ``y = sum_i c_i columns[i]``."""
    A = np.column_stack([np.asarray(c, float) for c in columns])
    return np.linalg.lstsq(A, np.asarray(y, float), rcond=None)[0]


def logged_rows(side: SideSetup) -> int:
    return steps_of(side) // side.log_stride + 1


def fixed_cost(prepared: Prepared, side: SideSetup, rounds: Rounds) -> float:
    """Wall time of ``simulate_side`` for a one-step run: compiling, building the controller, setting up."""
    one = dataclasses.replace(side, duration=side.timestep)
    best, _ = timed_min({"c": partial(testbench, prepared, one)}, rounds)
    return best["c"]


def logging_cost(cases: dict[str, tuple[Experiment, str]], rounds: Rounds) -> dict[str, float]:
    """Seconds per logged row: the same run logging every step and logging two rows."""
    rows, out = [], {}
    for label, (exp, which) in cases.items():
        prepared = prepare(exp.model_copy(update={"simulation": exp.simulation.model_copy(update={"log_samples": 10**7})}))
        side = prepared.sides[which]
        best, _ = timed_min({"every": partial(testbench, prepared, side), "two": partial(testbench, prepared, quiet(side))}, rounds)
        n = steps_of(side)
        out[label] = (best["every"] - best["two"]) / (n - 1)
        rows.append([label, str(n), f"{best['every'] / n * 1e6:.2f}", f"{best['two'] / n * 1e6:.2f}", f"{out[label] * 1e6:.2f}"])
    print("## The cost of logging (every step logged against two rows logged)\n")
    print(markdown(["run", "steps", "us/step, every step logged", "us/step, two rows logged", "us per logged row"], rows))
    print()
    return out


def scaling_duration(seconds: list[float], row_cost: float, rounds: Rounds) -> None:
    """Rigid arm, sliding mode: ``prepare``, ``simulate_side`` of the Earth arm and ``run`` against duration."""
    base = rigid_sliding_mode()
    res = []
    for sec in seconds:
        exp = base.model_copy(update={"duration": Duration(system2=f"{sec!r} s")})
        prep = np.inf
        for _ in range(rounds.minimum):
            start = time.perf_counter()
            prepared = prepare(exp)
            prep = min(prep, time.perf_counter() - start)
        side = prepared.sides["system2"]
        best, _ = timed_min({"c": partial(testbench, prepared, side)}, rounds)
        start = time.perf_counter()
        run(exp)
        t_run = time.perf_counter() - start
        res.append(
            {
                "s": sec,
                "steps": steps_of(side),
                "stride": side.log_stride,
                "logs": logged_rows(side),
                "prep": prep,
                "fixed": fixed_cost(prepared, side, rounds),
                "c": best["c"],
                "run": t_run,
            }
        )
    t_fixed = min(r["fixed"] for r in res)
    (per_step,) = lstsq([[r["steps"] for r in res]], [r["c"] - t_fixed - r["logs"] * row_cost for r in res])
    rows = []
    for r in res:
        pred = t_fixed + per_step * r["steps"] + row_cost * r["logs"]
        rows.append(
            [
                f"{r['s']:g}",
                f"{r['steps']} / {r['stride']}",
                f"{r['prep'] * 1e3:.1f}",
                f"{r['c']:.3f}",
                f"{r['c'] / r['steps'] * 1e6:.2f}",
                f"{pred:.3f} ({pred / r['c'] - 1:+.1%})",
                f"{r['run']:.3f}",
            ]
        )
    print("## Scaling with duration: rigid arm, sliding mode, Earth side\n")
    headers = ["Earth s", "steps / log stride", "prepare() ms", "simulate_side s", "us/step", "predicted s (residual)", "run() s, once"]
    print(markdown(headers, rows))
    print(
        f"\nfit: simulate_side = {t_fixed * 1e3:.1f} ms (a one-step run) + steps x {per_step * 1e6:.2f} us "
        f"+ logged rows x {row_cost * 1e6:.2f} us (measured above); run() = prepare() + both sides + evaluate()\n"
    )


def scaling_segments(segments: list[int], target_steps: int, row_cost: float, folder: Path, rounds: Rounds) -> None:
    """Flexible link, PD every step, against the segment count (runs of about ``target_steps`` steps)."""
    res = []
    for n in segments:
        h = prepare(flexible_pd(n, 1.0, folder)).sides["system1"].timestep
        seconds = float(f"{target_steps * h:.2g}")
        start = time.perf_counter()
        prepared = prepare(flexible_pd(n, seconds, folder))
        t_prep = time.perf_counter() - start
        side = prepared.sides["system1"]
        steps = steps_of(side)
        best, _ = timed_min(
            {
                "a": partial(raw_c_loop, prepared, side),
                "c": partial(testbench, prepared, side),
                "c0": partial(testbench, prepared, quiet(side)),
            },
            rounds,
        )
        fixed = fixed_cost(prepared, side, rounds)
        res.append(
            {
                "N": n,
                "nv": plant(side).nv,
                "h": side.timestep,
                "seconds": seconds,
                "steps": steps,
                "stride": side.log_stride,
                "logs": logged_rows(side),
                "prepare": t_prep,
                "fixed": fixed,
                "a": best["a"] / steps,
                "c0": (best["c0"] - fixed) / steps,
                "c": best["c"],
            }
        )
    ns = [r["N"] for r in res]
    a0, a1 = lstsq([[1.0] * len(ns), ns], [r["a"] * 1e6 for r in res])
    c0, c1 = lstsq([[1.0] * len(ns), ns], [r["c0"] * 1e6 for r in res])
    slope, icpt = np.polyfit(np.log(ns), np.log([r["h"] for r in res]), 1)
    rows = []
    for r in res:
        pred = r["fixed"] + r["steps"] * (c0 + c1 * r["N"]) * 1e-6 + r["logs"] * row_cost
        rows.append(
            [
                str(r["N"]),
                str(r["nv"]),
                f"{r['h'] * 1e6:.4g}",
                f"{r['seconds']:g}",
                f"{r['steps']} / {r['stride']}",
                f"{r['prepare'] * 1e3:.1f}",
                f"{r['fixed'] * 1e3:.1f}",
                f"{r['a'] * 1e6:.2f}",
                f"{r['c0'] * 1e6:.2f}",
                f"{r['c'] / r['steps'] * 1e6:.2f}",
                f"{r['c'] / r['seconds']:.3f}",
                f"{pred / r['seconds']:.3f} ({pred / r['c'] - 1:+.1%})",
            ]
        )
    print(f"## Scaling with segment count: flexible link, PD every step, Earth side, about {target_steps} steps each\n")
    headers = [
        "N",
        "nv",
        "step h (us)",
        "Earth s",
        "steps / log stride",
        "prepare() ms",
        "fixed ms",
        "(a) us/step",
        "(c) us/step, two rows logged",
        "(c) us/step",
        "(c) s per simulated s",
        "predicted (residual)",
    ]
    print(markdown(headers, rows))
    print(
        f"\nfit: (a) = {a0:.2f} + {a1:.3f} N us/step; (c) with two rows logged = {c0:.2f} + {c1:.3f} N us/step; "
        f"default step h = {np.exp(icpt) * 1e3:.4g} ms x N^{slope:.3f}; "
        f"predicted = fixed + steps x (c fit) + logged rows x {row_cost * 1e6:.2f} us (measured above)\n"
    )


# ------------------------------------------------------------------ main
def machine() -> str:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (
        f"{datetime.datetime.now().astimezone():%Y-%m-%d %H:%M %Z}; {os.cpu_count()} CPUs ({platform.machine()}), {cpu}; "
        f"Python {platform.python_version()}, mujoco {mujoco.__version__}, numpy {np.__version__}"
    )


def load() -> str:
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


#: Earth seconds of each flexible-link run: about 52,000 steps (log stride 3) at every segment count.
FLEX_SECONDS = {6: 6.0, 10: 2.0, 20: 0.5}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--repeat", type=int, default=7, help="least number of rounds per timing of the cost table; the minimum is reported (default 7)"
    )
    parser.add_argument(
        "--budget",
        type=float,
        default=8.0,
        help="more rounds while a row of the cost table has used less than this many seconds (default 8)",
    )
    parser.add_argument("--quick", action="store_true", help="short runs, one round (a smoke test, not a measurement)")
    args = parser.parse_args(argv)
    rounds = Rounds(1, 0.0, 1) if args.quick else Rounds(args.repeat, args.budget)
    # The scaling tables feed fits over several runs, so fewer rounds each keep the command
    # under five minutes; the cost table's ratios get the rounds.
    fit_rounds = Rounds(1, 0.0, 1) if args.quick else Rounds(3, 2.0)
    shrink = 0.05 if args.quick else 1.0
    started = time.perf_counter()
    if args.quick:
        print("QUICK RUN: short runs, one round each. A smoke test of this command, not a measurement.\n")
    print(f"machine: {machine()}\nload average before: {load()}\n")
    if os.getloadavg()[0] > 0.5:
        print("(the machine is busy: expect noisier, higher figures; rerun when the load average is below 0.5)\n")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        rows = [
            Row("rigid arm, sliding mode (Earth)", rigid_sliding_mode(), "system2"),
            Row("rigid arm, PD (Earth)", rigid_pd(), "system2"),
            Row("rigid arm, PID, ZOH (Earth)", rigid_pid_zoh(), "system2"),
        ]
        if args.quick:
            rows = [dataclasses.replace(r, exp=r.exp.model_copy(update={"duration": Duration(tau=1.0)})) for r in rows]
        rows += [Row(f"flexible link, PD, N = {n}", flexible_pd(n, s * shrink, folder), "system1", n) for n, s in FLEX_SECONDS.items()]
        rows += [
            Row(f"flexible link, PD at 1 kHz, N = {n}", flexible_pd(n, s * shrink, folder, 1e-3), "system1", n)
            for n, s in FLEX_SECONDS.items()
        ]
        warm = prepare(rows[0].exp)  # one untimed run first: imports, caches, the allocator's first pages
        testbench(warm, warm.sides[rows[0].side])
        headers, table = cost_table(rows, rounds)
        print("## Cost per physics step, microseconds (minimum over rounds)\n")
        print(markdown(headers, table))
        print()
        integrator_table(rows, fit_rounds)
        short = 0.1 if args.quick else 1.0
        log_cases = {
            "rigid arm, PD, 5.4 Earth s": (rigid_pd().model_copy(update={"duration": Duration(system2=f"{5.39 * short!r} s")}), "system2"),
            "flexible link, PD, N = 10, 1 s": (flexible_pd(10, short, folder), "system1"),
        }
        per_row = logging_cost(log_cases, fit_rounds)
        durations = [0.25, 0.5, 1.0] if args.quick else [1.0, 2.0, 4.0, 8.0, 16.0]
        scaling_duration(durations, per_row["rigid arm, PD, 5.4 Earth s"], fit_rounds)
        scaling_segments([4, 6, 10, 14, 20], 2000 if args.quick else 52000, per_row["flexible link, PD, N = 10, 1 s"], folder, fit_rounds)
    print(f"load average after: {load()}; total {time.perf_counter() - started:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
