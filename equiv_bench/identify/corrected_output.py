"""``predict`` of a distorted pair: the corrected prediction written beside the uncorrected one, and printed."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from equiv_bench.files import json_text, staged_run_dir, write_text
from equiv_bench.identify.predict import Prediction


def report_corrected(pred: Prediction, root: Path, *, samples: int, seed: int, out: dict[str, Any] | None = None) -> bool | None:
    """For a distorted pair: ``results/<experiment>/corrected-<run-id>/`` (corrected.json, report.html) and a summary on
    stdout (or in ``out`` for --json); whether the corrected prediction is within its bound. ``None`` for an undistorted pair."""
    from equiv_bench.distortion.page import write_prediction_page
    from equiv_bench.identify.corrected import corrected_prediction, is_distorted

    if not is_distorted(pred):
        return None
    corr = corrected_prediction(pred, samples=samples, seed=seed)
    data = corr.to_dict()
    with staged_run_dir(root, pred.prepared.experiment.name, prefix="corrected-") as (tmp, final):
        write_text(tmp / "corrected.json", json_text(data | {"run_dir": str(final)}))
        write_prediction_page(corr, tmp / "report.html")
    if out is not None:
        out["corrected"] = data["channels"] | {"within_bound": data["within_bound"], "run_dir": str(final)}
        return bool(data["within_bound"])
    groups = ", ".join(f"{g['group']} {g['distortion']:+.2%}" for g in data["distorted_groups"])
    print(f"  distorted pair ({groups}): corrected prediction = the log + (flight arm's simulation - prototype design's simulation)")
    print(f"    source: {data['source']}: {data['source_why']}")
    for c, ch in data["channels"].items():
        sens = f", by the sensitivities {ch['max_error_corrected_by_sensitivity']:.3e}" if "max_error_corrected_by_sensitivity" in ch else ""
        print(f"    {c:<7} uncorrected {ch['max_error_uncorrected']:.3e}  corrected {ch['max_error_corrected']:.3e} ({ch['improvement']:.1f}x closer{sens}); "
              f"bound {ch['max_bound']:.3e}: {'within' if ch['within_bound'] else 'OUTSIDE'} (max ratio {ch['max_error_over_bound']:.2f})")  # fmt: skip
    print(f"    written: {final} (corrected.json, report.html)")
    return bool(data["within_bound"])
