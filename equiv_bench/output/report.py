"""Writing a run: ``results/<experiment>/<run-id>/`` with report, trajectories and plots.

The folder is written under a hidden temporary name and renamed into place only when
complete, so a failed run leaves no half-written result, and a new run never reuses an
existing run id.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import shutil
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from equiv_bench.errors import InputError, OutputExistsError
from equiv_bench.experiment.runner import LABELS, RunResult, native_pd_reason
from equiv_bench.similitude.pi_groups import pi_groups
from equiv_bench.similitude.units import format_si


def package_versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("equiv-bench", "mujoco", "dm-control", "numpy", "pint", "pydantic", "matplotlib"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def compensation_summary(result: RunResult) -> dict[str, Any]:
    """Per compensated system: the largest extra effort F_x (Eq. 26) and whether F exceeds tau_max."""
    out: dict[str, Any] = {}
    for label, side in result.prepared.sides.items():
        traj = result.trajectories[label]
        if "compensation" not in traj.extra:
            continue
        fx = np.abs(traj.extra["compensation"]).max(axis=0)
        total = np.abs(traj.u).max(axis=0)
        joints = []
        for j in range(len(fx)):
            limit = side.plant.get(f"tau_max{j + 1}", float("inf"))
            joints.append(
                {
                    "joint": j + 1,
                    "max_abs_extra_effort_Nm": float(fx[j]),
                    "max_abs_torque_Nm": float(total[j]),
                    "tau_max_Nm": None if limit == float("inf") else limit,
                    "exceeds_actuator_limit": bool(total[j] > limit),
                }
            )
        out[label] = {"integrator": side.integrator, "joints": joints}
    return out


def _rows_on(hold: int, stride: int) -> str:
    """Which instants the rows of a run are (see ``runner.log_stride``)."""
    if hold <= 1:
        return "physics steps"
    if stride % hold == 0:
        return "sample instants only"
    return "physics steps between the samples, and every sample instant" if hold % stride == 0 else "physics steps"


def report_dict(result: RunResult) -> dict[str, Any]:
    """Everything ``report.json`` holds."""
    prep = result.prepared
    exp = prep.experiment
    sides = prep.sides
    return {
        "experiment": exp.name,
        "source": exp.source,
        "equivalent": result.equivalent,
        "expect_equivalent": exp.expect_equivalent,
        "expectation_met": None if exp.expect_equivalent is None else exp.expect_equivalent == result.equivalent,
        "tolerance": exp.tolerance,
        "decided_on": "max |q_hat_2 - q_hat_1| over the common tau grid",
        "errors": {name: asdict(err) for name, err in result.comparison.errors.items()},
        "tau_grid": {
            "start": float(result.comparison.tau[0]),
            "end": float(result.comparison.tau[-1]),
            "samples": len(result.comparison.tau),
        },
        "scale_factors": prep.scales.to_dict(),
        "pi_groups": {label: [g.to_dict() for g in pi_groups(sides[label].plant, sides["system1"].nominal.base)] for label in LABELS},
        "differing_groups": [m.to_dict() for m in result.differing],
        "systems": {
            label: {
                "name": s.plant.name,
                "nominal": s.nominal.name,
                "as_built_differs_from_nominal": s.plant is not s.nominal,
                "parameters": s.plant.to_dict()["parameters"],
                "timestep_s": s.timestep,
                "sample_steps": s.sample_steps,
                "duration_s": s.duration,
                "steps": result.trajectories[label].steps,
                "loop": result.trajectories[label].loop,
                "loop_why": "the plain PD law every step runs as MuJoCo actuators"
                if result.trajectories[label].loop == "native_pd"
                else f"the law in Python: {native_pd_reason(prep, s)}",
                "integrator": result.trajectories[label].integrator,
                "log_stride": s.log_stride,
                "logged_rows": len(result.trajectories[label].t),
                "rows_on": _rows_on(s.sample_steps, s.log_stride),
                "gains": {k: v.tolist() for k, v in s.gains.items()},
                "gain_units": {k: format_si(1.0, prep.controller_cls.dimensions()[k]).partition(" ")[2] or "1" for k in s.gains},
                "wall_seconds": result.wall_seconds.get(label),
            }
            for label, s in sides.items()
        },
        "controller": {"kind": exp.controller.kind, "designed_on": exp.controller.designed_on, "compensation": exp.controller.compensation},
        "compensation": compensation_summary(result),
        "settings": exp.model_dump(mode="json"),
        "versions": package_versions(),
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def check_results_root(results_root: Path) -> None:
    """InputError (``--results``) unless ``results_root`` is, or can be made, a writable folder; checked before long work."""
    try:
        results_root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("<argument>", "--results", str(results_root), f"a folder results can be written to ({exc.strerror})") from None
    if not os.access(results_root, os.W_OK):
        raise InputError("<argument>", "--results", str(results_root), "a folder results can be written to (not writable)")


def new_run_dir(results_root: Path, experiment: str, prefix: str = "") -> tuple[Path, Path]:
    """``(temporary dir, final dir)`` for a new run; the final name is never reused.

    ``prefix`` starts the run id (``sensitivity-``, ``sweep-``)."""
    parent = results_root / experiment
    check_results_root(results_root)
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("<argument>", "--results", str(results_root), f"a folder results can be written to ({exc.strerror})") from None
    stamp = prefix + time.strftime("%Y%m%d-%H%M%S")
    for i in range(1000):
        run_id = stamp if i == 0 else f"{stamp}-{i}"
        final = parent / run_id
        tmp = parent / f".{run_id}.partial"
        if final.exists() or tmp.exists():
            continue
        tmp.mkdir()
        return tmp, final
    raise OutputExistsError(f"no free run id under {parent}")


@contextmanager
def staged_run_dir(results_root: Path, experiment: str, prefix: str = "") -> Iterator[tuple[Path, Path]]:
    """Yield ``(temporary dir, final dir)``; the temporary one becomes the final one only when
    the block completes, and is removed on any error, so no half-written result is left."""
    tmp, final = new_run_dir(results_root, experiment, prefix)
    try:
        yield tmp, final
        tmp.rename(final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_trajectories(result: RunResult, folder: Path) -> list[Path]:
    """``trajectories.npz`` (both systems, dimensional and nondimensional) and one CSV per system."""
    arrays: dict[str, np.ndarray] = {}
    for label in LABELS:
        traj = result.trajectories[label]
        for name in ("t", "q", "qd", "u", "tip", "deflection", "qpos"):
            value = getattr(traj, name)
            if value is not None:
                arrays[f"{label}/{name}"] = value
        for name, value in result.nondimensional[label].items():
            arrays[f"{label}/hat_{name}"] = value
        for name, value in traj.extra.items():
            arrays[f"{label}/{name}"] = value
    npz = folder / "trajectories.npz"
    np.savez_compressed(npz, **arrays)
    paths = [npz]
    for label in LABELS:
        nd = result.nondimensional[label]
        traj = result.trajectories[label]
        path = folder / f"{label}.csv"
        cols: list[tuple[str, np.ndarray]] = [("t_s", traj.t), ("tau", nd["tau"])]
        for name in ("q", "qd", "torque", "tip", "deflection"):
            if name in nd:
                for c in range(nd[name].shape[1]):
                    cols.append((f"{name}_hat_{c + 1}", nd[name][:, c]))
        for c in range(traj.u.shape[1]):
            cols.append((f"torque_Nm_{c + 1}", traj.u[:, c]))
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow([c[0] for c in cols])
            w.writerows(zip(*(c[1].tolist() for c in cols), strict=True))
        paths.append(path)
    return paths


def write_run(result: RunResult, results_root: Path) -> Path:
    """Write the whole run folder; returns its final path."""
    exp = result.prepared.experiment
    with staged_run_dir(results_root, exp.name) as (tmp, final):
        (tmp / "report.json").write_text(json.dumps(report_dict(result), indent=2) + "\n")
        for label, side in result.prepared.sides.items():
            (tmp / f"{label}.xml").write_text(side.xml)
        if exp.output.trajectories:
            write_trajectories(result, tmp)
        if exp.output.plots:
            from equiv_bench.output.plots import write_plots

            write_plots(result, tmp)
    return final
