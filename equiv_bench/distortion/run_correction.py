"""``run`` of a distorted pair: the prototype's simulated motion corrected by the distortion's first-order effect.

In ``run`` both systems are simulated as designed, so the two-simulation correction of
:mod:`equiv_bench.identify.corrected` would return the flight arm's run itself. What a run can
show is how far the pi-group sensitivities explain the distortion (Sec. IV.A):

    y_corr = y_2 - sum_j X_j delta_j,     delta_j = ln Pi_j(2) / Pi_j(1)

beside the uncorrected ``y_2``, both against the flight arm's ``y_1``; the remainder is the
distortion's second-order effect (the bound of a first-order correction is that remainder).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from equiv_bench.experiment.compare import resample
from equiv_bench.experiment.runner import RunResult
from equiv_bench.similitude.scaling import differing_groups

CHANNELS = ("q", "qd", "torque")


def distorted_groups(result: RunResult) -> list[str]:
    """The pi groups (of nonzero parameters) in which the pair's systems *as designed* differ; [] if none or MJCF."""
    s1, s2 = result.prepared.sides["system1"].nominal, result.prepared.sides["system2"].nominal
    if s1 is None or s2 is None:
        return []
    return [m.name for m in differing_groups(s1, s2, base=s1.base, rtol=1e-6) if m.name in s1.parameters and s1.value(m.name) != 0]


def run_correction(result: RunResult) -> dict[str, Any] | None:
    """For a distorted pair: per channel the max error of the uncorrected and the first-order corrected prototype motion."""
    from equiv_bench.distortion.sensitivity import group_response
    from equiv_bench.similitude.catalogue import distortions

    names = distorted_groups(result)
    if not names or result.prepared.sides["system1"].as_built_differs or result.prepared.sides["system2"].as_built_differs:
        return None
    s1, s2 = result.prepared.sides["system1"].nominal, result.prepared.sides["system2"].nominal
    delta = distortions(s1, s2, names)  # type: ignore[arg-type]
    resp = group_response(result.prepared, names)
    comp = result.comparison
    nd1 = result.nondimensional["system1"]
    keep = np.isin(nd1["tau"], comp.tau)
    out: dict[str, Any] = {"source": "the pi-group sensitivities (first order): both systems are simulated as designed here",
                           "distorted_groups": {f"Pi_{n}": float(np.expm1(d)) for n, d in delta.items()}, "channels": {}}  # fmt: skip
    for c in CHANNELS:
        y1, y2 = nd1[c][keep], comp.system2_on_grid[c]
        corr = y2 - resample(resp.tau, resp.effect(delta, c), comp.tau)
        out["channels"][c] = {"max_error_uncorrected": float(np.abs(y2 - y1).max()), "max_error_corrected": float(np.abs(corr - y1).max())}
    return out


def correction_lines(info: dict[str, Any]) -> list[str]:
    groups = ", ".join(f"{k} {v:+.2%}" for k, v in info["distorted_groups"].items())
    lines = [f"distorted pair ({groups}); prototype corrected by {info['source']}:"]
    for c, v in info["channels"].items():
        u, k = v["max_error_uncorrected"], v["max_error_corrected"]
        lines.append(f"  {c:<7} max |prototype - flight| {u:.3e}, corrected {k:.3e}" + (f" ({u / k:.1f}x closer)" if k > 0 else ""))
    return lines
