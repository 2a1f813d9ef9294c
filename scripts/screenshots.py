"""The screenshots of the HTML pages in docs/img (docs/reports.md shows them): a run (the negative
control, with its video), a sweep, a sensitivity study, an identification, a prediction, the
index at phone width (390 px) and the negative control's worst video frame.

Runs the shipped experiments into a temporary results folder and photographs each page in
headless Chromium (Debian's package, driven by Playwright) at 1280 px wide, the top 1600 px (the
index: 390 px wide, its top 1200 px).

    .venv/bin/python scripts/screenshots.py [--no-identify]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"
IMG = ROOT / "docs" / "img"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-identify", action="store_true", help="skip the identification (about a minute)")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    from equiv_bench.cli import main as cli

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("no chromium (scripts/browser.sh installs it)", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "results"
        common = ["--results", str(root)]
        video = ["--video", "--fps", "10", "--seconds", "3", "--width", "960", "--height", "540", "--no-progress"]
        assert cli(["run", str(EXPERIMENTS / "rigid_arm_negative_control.yaml"), *video, *common]) == 0
        assert cli(["sweep", str(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"), "--no-progress", *common]) == 0
        assert cli(["sensitivity", str(EXPERIMENTS / "rigid_arm_pd_tolerances.yaml"), "--no-progress", *common]) == 0
        pages = {
            "page_run.png": next((root / "rigid_arm_negative_control").glob("2*")),
            "page_sweep.png": next((root / "rigid_arm_pd_tolerances").glob("sweep-*")),
            "page_sensitivity.png": next((root / "rigid_arm_pd_tolerances").glob("sensitivity-*")),
        }
        if not args.no_identify:
            log = Path(tmp) / "excitation.csv"
            assert cli(["make-log", str(EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_excitation.yaml"), "-o", str(log)]) == 0
            assert cli(["identify", str(EXPERIMENTS / "systems" / "rigid_arm_earth.yaml"), str(log),
                        "--experiment", str(EXPERIMENTS / "rigid_arm_prototype_pd.yaml"), "--no-progress", *common]) == 0  # fmt: skip
            ident = next((root / "earth_arm").glob("identify-*"))
            pages["page_identify.png"] = ident
            run_log = Path(tmp) / "pd_run.csv"
            assert cli(["make-log", str(EXPERIMENTS / "prototype_logs" / "rigid_arm_earth_pd_run.yaml"), "-o", str(run_log)]) == 0
            assert cli(["predict", str(EXPERIMENTS / "rigid_arm_prototype_pd.yaml"), str(run_log), "--identified", str(ident),
                        "--no-progress", *common]) == 0  # fmt: skip
            pages["page_predict.png"] = next((root / "rigid_arm_prototype_pd").glob("predict-*"))
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu", "--disable-background-networking"])
            for name, folder in pages.items():
                page = browser.new_page(viewport={"width": 1280, "height": 1600})
                page.goto((folder / "report.html").as_uri(), wait_until="load")
                page.screenshot(path=str(IMG / name))
                page.close()
                print(f"wrote {IMG / name}")
            page = browser.new_page(viewport={"width": 390, "height": 1200})
            page.goto((root / "index.html").as_uri(), wait_until="load")
            page.screenshot(path=str(IMG / "page_index_390.png"))
            page.close()
            print(f"wrote {IMG / 'page_index_390.png'}")
            browser.close()
        worst = pages["page_run.png"] / "worst_frame.png"
        if worst.is_file():
            shutil.copyfile(worst, IMG / "video_worst_frame.png")
            print(f"wrote {IMG / 'video_worst_frame.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
