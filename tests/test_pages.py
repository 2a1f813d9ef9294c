"""The HTML pages (issue 16): a self-contained report.html in every run folder and results/index.html,
checked in headless Chromium: the verdict present, every image loaded, no JavaScript error, readable
at 1280 px, working from a copied folder (no absolute paths)."""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import EXPERIMENTS
from pages import assert_rendered, browser_fixture, open_page

from equiv_bench.experiment.files import load_experiment
from equiv_bench.experiment.runner import run
from equiv_bench.output.report import write_run

pytestmark = pytest.mark.browser


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    yield from browser_fixture()


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Path]]:
    root = tmp_path_factory.mktemp("results")
    folders = {}
    for name in ("rigid_arm_sliding_mode", "rigid_arm_negative_control", "arm6_negative_control", "rigid_arm_friction_compensated"):
        folders[name] = write_run(run(load_experiment(EXPERIMENTS / f"{name}.yaml")), root)
    return root, folders


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("rigid_arm_sliding_mode", ["EQUIVALENT", "joint angles", "actuator torques", "Reproduces the paper's Fig. 3", "Pi_J1yy"]),
        ("rigid_arm_negative_control", ["NOT EQUIVALENT", "Pi_M2 0.100 -> 0.110 (+10%)", "differs"]),
        ("arm6_negative_control", ["NOT EQUIVALENT", "Model fields that break the common scale", "body 'forearm' mass"]),
        ("rigid_arm_friction_compensated", ["NOT EQUIVALENT (the motion agrees)", "compensation effort", "Reproduces the paper's Fig. 10"]),
    ],
)
def test_run_page_renders(browser: object, results: tuple[Path, dict[str, Path]], name: str, words: list[str], tmp_path: Path) -> None:
    folder = results[1][name]
    r = open_page(browser, folder / "report.html", tmp_path / "page.png")
    assert_rendered(r, words=words)
    assert (tmp_path / "page.png").stat().st_size > 10_000


def test_differing_groups_are_highlighted(results: tuple[Path, dict[str, Path]]) -> None:
    html = (results[1]["rigid_arm_negative_control"] / "report.html").read_text()
    row = html[html.index('<tr class="differs"><td>Pi_M2') :].split("</tr>")[0]
    assert "+10.0%" in row
    assert html.count('<tr class="differs"><td>Pi_') == 1  # only the group that differs


def test_a_copied_run_folder_still_works(browser: object, results: tuple[Path, dict[str, Path]], tmp_path: Path) -> None:
    """No absolute path inside: the page of a copied folder loads every image and links only files beside it."""
    root, folders = results
    copy = tmp_path / "elsewhere" / "run"
    shutil.copytree(folders["rigid_arm_sliding_mode"], copy)
    html = (copy / "report.html").read_text()
    assert str(root) not in html and "/work/" not in html and "file://" not in html
    r = open_page(browser, copy / "report.html")
    assert_rendered(r, words=["EQUIVALENT"])
    beside = [link for link in r.links if link != "../../index.html"]  # the index of the results root the folder came from
    assert beside and all((copy / link).is_file() for link in beside), r.links


def test_index_lists_every_run_newest_first(browser: object, results: tuple[Path, dict[str, Path]]) -> None:
    root, folders = results
    r = open_page(browser, root / "index.html")
    assert r.errors == [] and r.scroll_width <= 1280
    order = [n for n in r.text.split() if n in folders]
    assert sorted(order) == sorted(folders) and order == list(reversed(list(folders)))  # written in this order
    for link in r.links:
        assert (root / link).is_file(), link
    assert "NOT EQUIVALENT" in r.text and "EQUIVALENT" in r.text


def test_the_report_says_what_was_written(results: tuple[Path, dict[str, Path]]) -> None:
    folder = results[1]["rigid_arm_sliding_mode"]
    report = json.loads((folder / "report.json").read_text())
    assert {p["file"] for p in report["plots"]} >= {"angles.svg", "torques.svg", "error.svg"}
    html = (folder / "report.html").read_text()
    for p in report["plots"]:
        assert p["file"] in html


@pytest.fixture(scope="module")
def tolerance_pages(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A short sweep (with its advice) and a sensitivity study of the shipped PD tolerance experiment, through the CLI."""
    from test_sensitivity import trimmed_yaml

    from equiv_bench.cli import main

    folder = tmp_path_factory.mktemp("tolerance_pages")
    exp = trimmed_yaml(folder, duration={"tau": 2.0})
    root = folder / "results"
    common = ["--results", str(root), "--no-progress", "--executor", "serial"]
    assert main(["sweep", str(exp), "--samples", "24", *common]) == 0
    assert main(["sensitivity", str(exp), *common]) == 0
    return {k: next((root / "rigid_arm_pd_tolerances").glob(f"{k}-*")) for k in ("sweep", "sensitivity")} | {"root": root}


@pytest.mark.parametrize(
    ("kind", "words"),
    [("sweep", ["Yield", "What to do", "yield explained", "width alone for the target", "Tolerances drawn"]),
     ("sensitivity", ["parameters ranked", "Ranking (Sec. IV.A)", "l1 / k1", "allowed", "the file's width"])],
)  # fmt: skip
def test_tolerance_pages_render(browser: object, tolerance_pages: dict[str, Path], kind: str, words: list[str]) -> None:
    folder = tolerance_pages[kind]
    r = open_page(browser, folder / "report.html")
    assert_rendered(r, words=words)
    assert all((folder / link).is_file() for link in r.links), r.links
    index = open_page(browser, tolerance_pages["root"] / "index.html")
    assert kind in index.text and index.errors == []
