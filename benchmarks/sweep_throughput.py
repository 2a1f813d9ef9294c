"""Throughput of closed-loop sweeps on mujoco.batch against open-loop mujoco.rollout, measured side by side.

Run: ``.venv/bin/python benchmarks/sweep_throughput.py`` (about ten minutes on 2 cores;
``--quick`` for a smoke run of a minute). Prints Markdown (docs/tolerances.md quotes it) with the
machine, the versions, the load average before and after, and the date.

For the rigid arm (the Earth arm of ``experiments/rigid_arm_pd_tolerances.yaml``), the
flexible link (the Moon link of ``experiments/flexible_link_pd_tolerances.yaml`` as shipped: 5 modal segments)
and the seven-joint MJCF arm (the Earth arm of ``experiments/arm7_pd_tolerances.yaml``, its
sampled models made from the file's fields but the motors' gear, so that the native PD row runs
the same arms) it measures, on ``os.cpu_count()`` threads and ``--samples`` runs (as-built plants drawn from
the file's tolerances), each law's closed loop as a sweep runs it (the models prepared, the law
in numpy between ``mujoco.batch`` steps, every row logged and handed over), against two yardsticks
measured in the same round:

* **open loop**: ``mujoco.rollout`` of the same number of copies of the nominal model, the same
  steps and threads, no control (pure C stepping: the ceiling of every row);
* **C work**: that rollout plus, per law evaluation, ``k`` velocity-stage forwards of a batch of
  the model the law evaluates (``k`` = 1 for sliding mode, 2 for the compensation, which needs
  the design model and each as-built plant), timed as
  ``mujoco.batch.forward(stage=mjSTAGE_VEL)`` calls with the same outputs bound: the physics a
  model-based row cannot avoid, done in C.

Targets (issue 17): model-free laws (PD, PID, holds) at least 70% of open loop; model-based
laws (sliding mode, the compensation) at least 40% of open loop, and aiming at 80% of their
C work. Every timing is wall time; rows and yardsticks are interleaved in ``--rounds`` rounds
(a busy machine slows all alike) and each ratio is taken within its round: the table gives the
median ratio over rounds, its range, and the best steps/s. Core-us per step = threads x wall /
steps. Then: the ratio against batch size (16 to 4096) for two laws, and whole sweeps
(``tolerances.sweep``, full duration: drawing, building every model, the deviation metric).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from equiv_bench.experiment.batched import simulate_batch  # noqa: E402
from equiv_bench.experiment.files import load_experiment  # noqa: E402
from equiv_bench.experiment.runner import Prepared, make_controller, plant_model, prepare  # noqa: E402
from equiv_bench.tolerances import draws  # noqa: E402
from equiv_bench.tolerances.draws import draw_values, tolerance_specs  # noqa: E402
from equiv_bench.tolerances.executors import cpu_count  # noqa: E402
from equiv_bench.tolerances.runs import NATIVE, RunContext, batch_model, compensates, native_pd_model, run_path  # noqa: E402
from equiv_bench.tolerances.sweep import sweep  # noqa: E402

EXPERIMENTS = ROOT / "experiments"
_VEL = mujoco.mjtStage.mjSTAGE_VEL
_SM = {"kind": "sliding_mode", "designed_on": "system2", "gains": {"lambda": "10 1/s", "K": "10 1/s^2", "Delta": "0.17 1/s"}}
_SM_FLEX = {"kind": "sliding_mode", "designed_on": "system1", "gains": {"lambda": "5 1/s", "K": "20 1/s^2", "Delta": "1 1/s"}}
_PID = {"kind": "pid", "designed_on": "system1", "gains": {"Kp": "20000 N*m/rad", "Ki": "8000 N*m/(rad*s)", "Kd": "12000 N*m*s/rad"}}


@dataclass(frozen=True)
class Law:
    name: str
    controller: dict[str, object] | None  #: None: the file's
    model_based: int  #: design-model (and plant) evaluations per step: 0 model-free
    batch: bool = False  #: force the vectorised law (a PD law would run as native actuators)


RIGID = (
    "rigid_arm_pd_tolerances.yaml",
    (
        Law("PD (native actuators)", None, 0),
        Law("PD, vectorised law", None, 0, batch=True),
        Law(
            "PD, hold tau 0.01",
            {"kind": "pd", "designed_on": "system2", "gains": {"Kp": "400 N*m/rad", "Kd": "60 N*m*s/rad"}, "period": {"tau": 0.01}},
            0,
        ),
        Law("PID, hold tau 0.01", _PID | {"period": {"tau": 0.01}}, 0),
        Law("sliding mode", _SM, 1),
        Law("sliding mode, hold tau 0.01", _SM | {"period": {"tau": 0.01}}, 1),
        Law("compensated PID (Eq. 25)", _PID | {"compensation": True}, 2),
    ),
)
_SM_ARM7 = {"kind": "sliding_mode", "designed_on": "system1", "gains": {"lambda": "10 1/s", "K": "20 1/s^2", "Delta": "0.5 1/s"}}
ARM7 = (
    "arm7_pd_tolerances.yaml",
    (
        Law("PD (native actuators)", None, 0),
        Law("PD, vectorised law", None, 0, batch=True),
        Law("PD, hold 10 ms", {"kind": "pd", "designed_on": "system1", "gains": None, "period": {"system1": "10 ms"}}, 0),
        Law("sliding mode", _SM_ARM7, 1),
    ),
)
FLEX = (
    "flexible_link_pd_tolerances.yaml",
    (
        Law("PD (native actuators)", None, 0),
        Law("PD, vectorised law", None, 0, batch=True),
        Law("sliding mode", _SM_FLEX, 1),
        Law(
            "compensated PD (Eq. 25)",
            {"kind": "pd", "designed_on": "system1", "gains": {"Kp": "5 N*m/rad", "Kd": "1 N*m*s/rad"}, "compensation": True},
            2,
        ),
    ),
)


def experiment(folder: Path, shipped: str, law: Law, duration: dict[str, object] | None) -> Prepared:
    """The shipped tolerance experiment with the law's controller (and a shorter run), prepared."""
    data = yaml.safe_load((EXPERIMENTS / shipped).read_text())
    for key in ("system1", "system2"):
        ref = data[key]
        data[key] = (
            str(EXPERIMENTS / ref)
            if isinstance(ref, str)
            else {k: (str(EXPERIMENTS / v) if k in ("file", "design", "model") else v) for k, v in ref.items()}
        )
    if law.controller is not None:
        data["controller"] = law.controller | ({"gains": data["controller"]["gains"]} if law.controller.get("gains") is None else {})
    if isinstance(data["system1"], dict) and data["system1"].get("model") is not None:  # an MJCF arm: the motors as built, so that native PD runs the same arms
        params = data["tolerances"]["parameters"]
        data["tolerances"]["parameters"] = {k: v for k, v in params.items() if not k.startswith("actuator.")}
    if duration is not None:
        data["duration"] = duration
    path = folder / f"{shipped.removesuffix('.yaml')}_{abs(hash(law.name))}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return prepare(load_experiment(path))


def sampled_plants(prepared: Prepared, samples: int) -> list:  # type: ignore[type-arg]
    exp = prepared.experiment
    label = exp.tolerances.system  # type: ignore[union-attr]
    params = tolerance_specs(exp, prepared.sides[label])
    return draws.sampled_plants(prepared, label, params, draw_values(params, samples, exp.tolerances.seed))  # type: ignore[union-attr]


class Row:
    """One law's closed loop on prebuilt models: a callable returning wall seconds."""

    def __init__(self, prepared: Prepared, law: Law, plants: list, threads: int) -> None:  # type: ignore[type-arg]
        label = prepared.experiment.tolerances.system  # type: ignore[union-attr]
        self.side = side = prepared.sides[label]
        path = run_path(prepared, label)
        self.path = "batch" if law.batch else ("native" if path == NATIVE else "batch")
        self.prepared, self.law, self.threads = prepared, law, threads
        context = RunContext(prepared, label, path)
        if self.path == "native":
            self.models = [native_pd_model(side, p) for p in plants]
        else:
            self.models = [batch_model(side, p) for p in plants]
        self.compensate = compensates(context, plants[0]) and not self.path == "native"
        nstep = round(side.duration / side.timestep)
        self.steps = len(plants) * nstep
        self.law_calls = nstep // side.sample_steps + 1  #: the law's evaluations per run (at k = 0, s, 2s, ...)

    def __call__(self) -> float:
        from equiv_bench.control.native_pd import NativePDCommand

        side, ref = self.side, self.prepared.reference
        if self.path == "native":
            controller = NativePDCommand(side.gains, side.n_joints, joints=side.joints)
            constant_after = max(ref.move_tau, 0.0) / side.Omega * (1 + 1e-12)
        else:
            controller = make_controller(self.prepared, replace(side, compensate=self.compensate))
            constant_after = None
        start = time.perf_counter()
        self.loaded = simulate_batch(
            self.models, controller, lambda t: ref.target(t, side.Omega), ref.start, side.duration,
            sample_steps=side.sample_steps, log_stride=side.log_stride, nthread=self.threads,
            on_rows=lambda block: None, constant_after=constant_after, joints=side.joints,
        ).models  # fmt: skip
        return time.perf_counter() - start


def open_loop(prepared: Prepared, samples: int, threads: int) -> Callable[[], float]:
    side = prepared.sides[prepared.experiment.tolerances.system]  # type: ignore[union-attr]
    model = plant_model(side)
    nstep = round(side.duration / side.timestep)
    data = mujoco.MjData(model)
    data.qpos[side.joints.qpos_index] = prepared.reference.start
    mujoco.mj_forward(model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, x0, spec)
    control = np.zeros((1, 1, model.nu))
    pool = mujoco.rollout.Rollout(nthread=threads if threads > 1 else 0)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    state = np.empty((samples, nstep, len(x0)))
    sensor = np.empty((samples, nstep, model.nsensordata))

    def run() -> float:
        start = time.perf_counter()
        pool.rollout([model] * samples, datas, x0[None], control, nstep=nstep, state=state, sensordata=sensor)
        return time.perf_counter() - start

    return run


def forwards(prepared: Prepared, samples: int, threads: int) -> Callable[[], float]:
    """``nstep`` velocity-stage forwards of a batch of the design model, the law's outputs bound."""
    side = prepared.sides[prepared.experiment.tolerances.system]  # type: ignore[union-attr]
    design = mujoco.MjModel.from_xml_string(side.design_xml)
    batch = mujoco.batch.Batch(design, samples, threads)
    for name in ("M", "qfrc_bias", "qfrc_passive"):
        batch.bind(name)
    batch.bind("qpos")[:, side.joints.qpos_index] = prepared.reference.start
    nstep = round(side.duration / side.timestep)

    def run() -> float:
        start = time.perf_counter()
        for _ in range(nstep):
            batch.forward(stage=_VEL)
        return time.perf_counter() - start

    return run


def rounds(fns: dict[str, Callable[[], float]], n: int, cpu: dict[str, list[float]] | None = None) -> dict[str, list[float]]:
    """Every callable once per round, in turn; ``n`` rounds (after one warm-up round): wall seconds (CPU seconds into ``cpu``)."""
    for fn in fns.values():
        fn()
    out: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(n):
        for k, fn in fns.items():
            c0 = time.process_time()
            out[k].append(fn())
            if cpu is not None:
                cpu.setdefault(k, []).append(time.process_time() - c0)
    return out


def table(
    system: str, rows: dict[str, Row], times: dict[str, list[float]], cpu: dict[str, list[float]], threads: int, steps: int, nstep: int
) -> list[str]:
    """Markdown rows: steps/s (best), core-us per step (CPU, and threads x wall), ratios to open loop and to C work, target."""
    ol, fwd = times["open loop"], times["forward"]
    lines = []

    def ratio(ts: list[float], ref: list[float]) -> tuple[float, float, float]:
        r = [b / a for a, b in zip(ts, ref, strict=True)]  # yardstick time / row time = the row's throughput ratio
        return statistics.median(r), min(r), max(r)

    def fmt(r: tuple[float, float, float]) -> str:
        return f"{r[0]:.0%} ({r[1]:.0%}-{r[2]:.0%})"

    ks = sorted({row.law.model_based * row.law_calls for row in rows.values() if row.law.model_based})
    cpu_ol, cpu_fwd = min(cpu["open loop"]), min(cpu["forward"])  # CPU seconds: less moved by other work than wall time
    lines.append(
        f"| {system} | open loop: mujoco.rollout, no control (yardstick) | C | {steps / min(ol):,.0f} | {cpu_ol / steps * 1e6:.2f}, {threads * min(ol) / steps * 1e6:.2f} | 100% | | 100% | |"
    )
    for k in ks:
        work = [a + b * k / nstep for a, b in zip(ol, fwd, strict=True)]
        cpu_work = cpu_ol + cpu_fwd * k / nstep
        lines.append(
            f"| {system} | C work: open loop + {k / nstep:g} velocity-stage forward(s) per step (yardstick) | C | {steps / min(work):,.0f} | "
            f"{cpu_work / steps * 1e6:.2f}, | {fmt(ratio(work, ol))} | 100% | {cpu_ol / cpu_work:.0%} | |"
        )
    for name, row in rows.items():
        ts = times[name]
        r_ol = ratio(ts, ol)
        if row.law.model_based:
            k = row.law.model_based * row.law_calls
            work = [a + b * k / nstep for a, b in zip(ol, fwd, strict=True)]
            r_cw = ratio(ts, work)
            target = f"40% of open loop: {'met' if r_ol[0] >= 0.40 else '**not met**'}; 80% of C work: {'met' if r_cw[0] >= 0.80 else '**not met**'}"
            cell = fmt(r_cw)
            cpu_cell = f"{cpu_ol / min(cpu[name]):.0%}, {(cpu_ol + cpu_fwd * k / nstep) / min(cpu[name]):.0%}"
        else:
            target = f"70% of open loop: {'met' if r_ol[0] >= 0.70 else '**not met**'}"
            cell = ""
            cpu_cell = f"{cpu_ol / min(cpu[name]):.0%}"
        lines.append(
            f"| {system} | {name} | {row.path}, {row.loaded} | {steps / min(ts):,.0f} | {min(cpu[name]) / steps * 1e6:.2f}, "
            f"{threads * min(ts) / steps * 1e6:.2f} | {fmt(r_ol)} | {cell} | {cpu_cell} | {target} |"
        )
    return lines


def measure_system(
    spec: tuple[str, tuple[Law, ...]], duration: dict[str, object], samples: int, threads: int, n_rounds: int, folder: Path
) -> tuple[list[str], str]:
    shipped, laws = spec
    base = experiment(folder, shipped, laws[0], duration)
    plants = sampled_plants(base, samples)
    fns: dict[str, Callable[[], float]] = {"open loop": open_loop(base, samples, threads), "forward": forwards(base, samples, threads)}
    rows = {}
    for law in laws:
        prepared = experiment(folder, shipped, law, duration)
        rows[law.name] = Row(prepared, law, plants, threads)
        fns[law.name] = rows[law.name]
    cpu: dict[str, list[float]] = {}
    times = rounds(fns, n_rounds, cpu)
    side = base.sides[base.experiment.tolerances.system]  # type: ignore[union-attr]
    nstep = round(side.duration / side.timestep)
    what = f"{side.name} ({shipped}, nq = {plant_model(side).nq}): {samples} runs x {nstep} steps of {side.timestep * 1e6:.1f} us"
    return table(side.name, rows, times, cpu, threads, samples * nstep, nstep), what


def scaling(folder: Path, threads: int, sizes: list[int], n_rounds: int, total: int) -> list[str]:
    """Ratio to open loop against batch size, for a model-free and a model-based law of the rigid arm."""
    shipped, laws = RIGID
    chosen = [law for law in laws if law.name in ("PD, hold tau 0.01", "sliding mode")]
    lines = [
        "| runs per batch | steps per run | " + " | ".join(f"{law.name}: steps/s, vs open loop" for law in chosen) + " |",
        "|---:|---:|" + "---:|" * len(chosen),
    ]
    for n in sizes:
        probe = experiment(folder, shipped, chosen[0], None)
        side = probe.sides["system2"]
        full = round(side.duration / side.timestep)
        nstep = max(200, min(full, total // n))
        duration = {"tau": nstep * side.timestep * side.Omega * (1 - 1e-9)}
        base = experiment(folder, shipped, chosen[0], duration)
        plants = sampled_plants(base, n)
        fns: dict[str, Callable[[], float]] = {"open loop": open_loop(base, n, threads)}
        for law in chosen:
            fns[law.name] = Row(experiment(folder, shipped, law, duration), law, plants, threads)
        times = rounds(fns, n_rounds)
        steps = n * round(base.sides["system2"].duration / base.sides["system2"].timestep)
        cells = []
        for law in chosen:
            r = statistics.median(a / b for a, b in zip(times["open loop"], times[law.name], strict=True))
            cells.append(f"{steps / min(times[law.name]):,.0f}, {r:.0%}")
        lines.append(f"| {n} | {steps // n} | " + " | ".join(cells) + " |")
    return lines


def whole_sweeps(folder: Path, threads: int, samples: dict[str, int]) -> list[str]:
    """``tolerances.sweep`` end to end (full duration), each against an open loop of the same runs measured next to it."""
    lines = [
        "| system | law | samples | path | sweep steps/s | open loop steps/s | ratio | wall s |",
        "|---|---|---:|---|---:|---:|---:|---:|",
    ]
    for spec, key in ((RIGID, "rigid"), (FLEX, "flex"), (ARM7, "arm7")):
        if key not in samples:
            continue
        shipped, laws = spec
        for law in laws:
            if law.batch:
                continue
            prepared = experiment(folder, shipped, law, None)
            n = samples[key]
            ol = open_loop(prepared, n, threads)
            t_ol = ol()
            result = sweep(prepared.experiment, samples=n, executor="local", progress=False)
            t_ol = min(t_ol, ol())
            side = prepared.sides[prepared.experiment.tolerances.system]  # type: ignore[union-attr]
            ol_sps = n * round(side.duration / side.timestep) / t_ol
            lines.append(
                f"| {side.name} | {law.name} | {n} | {result.path} | {result.throughput:,.0f} | {ol_sps:,.0f} | "
                f"{result.throughput / ol_sps:.0%} | {result.wall_seconds:.1f} |"
            )
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1024, help="runs per batch, rigid arm (default 1024)")
    parser.add_argument("--flex-samples", type=int, default=256, help="runs per batch, flexible link (default 256)")
    parser.add_argument("--arm7-samples", type=int, default=256, help="runs per batch, seven-joint MJCF arm (default 256)")
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    parser.add_argument("--quick", action="store_true", help="a smoke run: small batches, two rounds, no whole sweeps")
    parser.add_argument("--parts", default="rigid,flex,arm7,scaling,sweeps", help="what to measure (default: rigid,flex,arm7,scaling,sweeps)")
    args = parser.parse_args()
    threads = cpu_count()
    if args.quick:
        args.samples, args.flex_samples, args.arm7_samples, args.rounds = 64, 16, 16, 2
    load_before = os.getloadavg()
    started = time.strftime("%Y-%m-%d %H:%M %Z")
    out: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        parts = set(args.parts.split(","))
        rigid, rigid_what = (
            measure_system(RIGID, {"tau": 2.0}, args.samples, threads, args.rounds, folder) if "rigid" in parts else ([], "")
        )
        flex, flex_what = (
            measure_system(FLEX, {"system2": "0.3 s"}, args.flex_samples, threads, args.rounds, folder) if "flex" in parts else ([], "")
        )
        arm7, arm7_what = (
            measure_system(ARM7, None, args.arm7_samples, threads, args.rounds, folder) if "arm7" in parts else ([], "")
        )
        sizes = [16, 64, 256] if args.quick else [16, 64, 256, 1024, 4096]
        scale = scaling(folder, threads, sizes, max(2, args.rounds - 2), 200_000 if args.quick else 2_000_000) if "scaling" in parts else []
        chosen = {k: v for k, v in {"rigid": 256, "flex": 32, "arm7": 256}.items() if k in parts}
        sweeps = whole_sweeps(folder, threads, chosen) if "sweeps" in parts and not args.quick else []
    load_after = os.getloadavg()
    out.append(f"# sweep throughput, {started}")
    out.append("")
    out.append(
        f"Machine: {threads} CPUs (os.cpu_count), {platform.machine()}, Python {platform.python_version()}, "
        f"mujoco {mujoco.__version__}, numpy {np.__version__}; load average {load_before[0]:.2f} before, {load_after[0]:.2f} after."
    )
    out.append(f"Runs: {'; '.join(w for w in (rigid_what, flex_what, arm7_what) if w)}; {threads} threads; {args.rounds} rounds (median ratio, range over rounds, best steps/s).")
    out.append("")
    out.append(
        "| system | law | path, models | steps/s | core-us per step (CPU, threads x wall) | vs open loop | vs C work | CPU: vs open loop, vs C work | target |"
    )
    out.append("|---|---|---|---:|---:|---:|---:|---:|---|")
    out.extend(rigid + flex + arm7)
    if scale:
        out.append("")
        out.append("Scaling with batch size (rigid arm; each ratio against an open loop of the same runs, same round):")
        out.append("")
        out.extend(scale)
    if sweeps:
        out.append("")
        out.append("Whole sweeps (tolerances.sweep, local executor, full duration: drawing, building every model, the metric):")
        out.append("")
        out.extend(sweeps)
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
