"""`equiv-bench check-scaled` with its default excitation on the shipped models and dm_control's
suite: the deviation, how much each model alone amplifies a 1e-12 relative perturbation, the
largest ratio of the deviation to that amplified rounding of the state, and the verdict.
Prints the Markdown table of docs/scaling_models.md (mass x2.5, length x0.4, gravity 1.62 m/s^2;
swimmer and fish, which have no gravity, time x0.37).

    .venv/bin/python benchmarks/check_scaled_figures.py
"""

from __future__ import annotations

import sys
import tempfile
import warnings
from pathlib import Path

import dm_control

from equiv_bench.mjcf import check_scaled, load_spec, random_controls, resolve_factors, scale_file, spec_actuator_units
from equiv_bench.mjcf.dimensions import model_factors
from equiv_bench.models.timestep import capture_mujoco_warnings

ROOT = Path(__file__).resolve().parents[1]
SUITE = Path(dm_control.__file__).parent / "suite"
MODELS = [ROOT / "models" / f for f in ("rigid_arm_moon.xml", "flexible_link_moon.xml", "arm6.xml")] + [
    SUITE / f"{n}.xml"
    for n in ("pendulum", "acrobot", "cartpole", "point_mass", "reacher", "swimmer", "fish", "cheetah", "hopper",
              "stacker", "manipulator", "quadruped", "walker", "humanoid", "humanoid_CMU")
]  # fmt: skip
STEPS = 1000


def main() -> int:
    capture_mujoco_warnings()
    print("| model | contacts (max) | max deviation | amplification of 1e-12 | state size | / rounding | verdict | solver to convergence | explanation |")
    print("|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for path in MODELS:
            out = Path(tmp) / path.name
            spec = load_spec(path)
            gravity = sum(g * g for g in spec.option.gravity) > 0
            choice = {"gravity": 1.62, "length": 0.4, "mass": 2.5} if gravity else {"time": 0.37, "length": 0.4, "mass": 2.5}
            scale_file(path, out, **choice, force=True)
            m1, m2 = load_spec(path).compile(), load_spec(out).compile()
            g1 = float(sum(g * g for g in m1.opt.gravity) ** 0.5)
            f = resolve_factors(**choice, model_gravity=g1) if gravity else model_factors(2.5, 0.4, 0.37)
            units = spec_actuator_units(load_spec(path))
            u = random_controls(m1, units, STEPS, 0, hold=STEPS // 20)
            r = check_scaled(m1, m2, units, f, steps=STEPS, perturb=0.1, controls=u)
            exact = "-" if r.exact_solver_deviation is None else f"{r.exact_solver_deviation:.1e}"
            why = "-" if r.equivalent else "solver" if r.exact_solver_deviation is not None and r.exact_solver_deviation <= r.tol else (
                "sensitive dynamics" if r.sensitive else "not a scaled copy"
            )
            print(
                f"| {path.stem} | {r.max_contacts} | {r.max_deviation:.1e} | {r.amplification:.1e} | {r.state_size:.2g} | "
                f"{r.rounding_ratio:.2g} | {r.verdict} | {exact} | {why} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
