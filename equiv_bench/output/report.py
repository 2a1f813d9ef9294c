"""Writing a run: ``results/<experiment>/<run-id>/`` with report, trajectories and plots.

The folder is written under a hidden temporary name and renamed into place only when
complete, so a failed run leaves no half-written result, and a new run never reuses an
existing run id.
"""

from __future__ import annotations

import csv
import platform
import time
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO, Any

import numpy as np

from equiv_bench import signals
from equiv_bench.experiment.runner import LABELS, RunResult, native_pd_reason
from equiv_bench.files import check_output_dir, staged_run_dir
from equiv_bench.output.outcome import outcome
from equiv_bench.output.strip import command_line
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
            limit = side.plant.get(f"tau_max{j + 1}", float("inf")) if side.plant is not None else float("inf")
            if "tau_max" in side.gains:  # the law's own clip
                limit = min(limit, float(side.gains["tau_max"][j]))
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
        "expectation_met": result.verdict.meets(exp.expect_equivalent),
        "outcome": outcome(result.verdict.equivalent, result.verdict.motion_equivalent, exp.expect_equivalent).to_dict(),
        "command": command_line(),
        "verdict": result.verdict.to_dict(),
        "tolerance": exp.channel_tolerances(),
        "decided_on": "every channel (q, qd, torque; deflection for the flexible link; every uncontrolled joint of an MJCF scene): "
        "max |x_hat_2 - x_hat_1| over the common tau grid, relative to the channel's scale on system 1 (the larger of its range and "
        "its peak magnitude), at most its tolerance; a chaotic scene: the channels before the rounding floor nears the tolerance, "
        "and the outcomes of perturbed ensembles by a two-sample test (verdict.chaos)",
        "errors": {name: err.to_dict() for name, err in result.comparison.errors.items()},
        "tau_grid": {
            "start": float(result.comparison.tau[0]),
            "end": float(result.comparison.tau[-1]),
            "samples": len(result.comparison.tau),
        },
        "scale_factors": prep.scales.to_dict(),
        "pi_groups": {label: [g.to_dict() for g in pi_groups(sides[label].plant, sides["system1"].nominal.base)] for label in LABELS}
        if sides["system1"].plant is not None
        else None,
        "differing_groups": [m.to_dict() for m in result.differing],
        "differing_model_fields": [m.to_dict() for m in prep.mismatches],
        "systems": {
            label: {
                "name": s.name,
                "nominal": s.nominal.name if s.nominal is not None else s.model.name.removesuffix("_as_built"),  # type: ignore[union-attr]
                "as_built_differs_from_nominal": s.as_built_differs,
                "parameters": s.plant.to_dict()["parameters"] if s.plant is not None else None,
                "parameters_as_written": {k: q.text for k, q in s.plant.parameters.items()} if s.plant is not None else None,
                "gravity": s.gravity,
                "model_errors": s.model.errors if s.model is not None else None,
                "joints": list(s.joints.names),
                "actuation": s.model.actuation if s.model is not None else "motors",
                "references": {"Omega_per_s": s.refs.Omega, "length_m": s.refs.length, "torque_Nm": s.refs.torque},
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
        "created_unix": time.time(),
    }


#: zlib level of ``trajectories.npz``: level 1 writes in half the time of numpy's default (6) for
#: about 1% more bytes (float64 signals compress little at any level).
NPZ_COMPRESSLEVEL = 1


def check_results_root(results_root: Path) -> None:
    """One error line, before long work, unless ``results_root`` can take a run folder (:func:`equiv_bench.files.check_output_dir`)."""
    check_output_dir(results_root, what="results folder (--results)")


@contextmanager
def _member(zf: zipfile.ZipFile, name: str) -> Iterator[IO[bytes]]:
    """A new member of ``zf``, opened whole: a signal inside :mod:`zipfile`'s ``open`` would leave
    the archive unable to close (its ValueError replacing the signal), so it is held until then."""
    member: IO[bytes] | None = None
    try:
        with signals.held():
            member = zf.open(name, "w", force_zip64=True)
    except BaseException:
        if member is not None:
            member.close()
        raise
    with member:
        yield member


def save_npz(path: Path, arrays: dict[str, np.ndarray]) -> Path:
    """``np.savez_compressed`` at :data:`NPZ_COMPRESSLEVEL` (the same format; ``np.load`` reads it)."""
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=NPZ_COMPRESSLEVEL) as zf:
        for name, value in arrays.items():
            with _member(zf, f"{name}.npy") as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)
    return path


def write_trajectories(result: RunResult, folder: Path) -> Path:
    """``trajectories.npz``: both systems, dimensional and nondimensional, every logged row."""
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
    return save_npz(folder / "trajectories.npz", arrays)


def write_csv(result: RunResult, folder: Path) -> list[Path]:
    """One CSV per system: time, tau, the nondimensional channels and the torques in N m."""
    paths = []
    for label in LABELS:
        nd = result.nondimensional[label]
        traj = result.trajectories[label]
        path = folder / f"{label}.csv"
        cols: list[tuple[str, np.ndarray]] = [("t_s", traj.t), ("tau", nd["tau"])]
        for name in ("q", "qd", "torque", "tip", "deflection"):
            if name in nd:
                for c in range(nd[name].shape[1]):
                    cols.append((f"{name}_hat_{c + 1}", nd[name][:, c]))
        for name in (k for k in nd if ":" in k):  # uncontrolled joints and contact forces (equiv_bench.experiment.objects)
            key = name.replace(":", "_").replace(" ", "_")
            for c in range(nd[name].shape[1]):
                cols.append((f"{key}_hat_{c + 1}", nd[name][:, c]))
        for c in range(traj.u.shape[1]):
            cols.append((f"torque_Nm_{c + 1}", traj.u[:, c]))
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow([c[0] for c in cols])
            w.writerows(zip(*(c[1].tolist() for c in cols), strict=True))
        paths.append(path)
    return paths


def written_files(folder: Path) -> dict[str, int]:
    """``name -> bytes`` of every file in a run folder (``report.json`` lists what the run wrote)."""
    return {p.name: p.stat().st_size for p in sorted(folder.iterdir()) if p.is_file()}


def write_run(result: RunResult, results_root: Path, *, csv: bool | None = None) -> Path:
    """Write the whole run folder; returns its final path.

    ``csv``: also one CSV per system (default: the experiment's ``output.csv``). ``report.json``
    is written last and lists every other file of the folder with its size (``written``)."""
    exp = result.prepared.experiment
    with staged_run_dir(results_root, exp.name) as (tmp, final):
        for label, side in result.prepared.sides.items():
            (tmp / f"{label}.xml").write_text(side.xml)
        if exp.output.trajectories:
            write_trajectories(result, tmp)
        if exp.output.csv if csv is None else csv:
            write_csv(result, tmp)
        if exp.output.plots:
            from equiv_bench.output.plots import write_plots

            report_plots = [
                {"file": p.path.name, "caption": p.caption, "paper_figure": p.paper_figure} for p in write_plots(result, tmp)
            ]
        else:
            report_plots = []
        from equiv_bench.output.html import write_index, write_page_and_report

        report = report_dict(result) | {"plots": report_plots, "run_id": final.name}
        write_page_and_report(tmp, report)  # report.json lists every other file of the folder with its true size
    write_index(results_root)
    return final
