"""Pages a review board trusts (issue 26), checked on the rendered page in headless Chromium:
the outcome against the expectation apart from the physics (the negative control's banner says
it passed as expected and is not styled as a failure; a negative control that passes is), the
compared strip with both systems' gravities and the versions on the first screen, the reason
beside the verdict with its parameter's row highlighted, and the index's outcome column visible
at 390 px. (Predict's two badges are checked in tests/test_identify.py, on the prediction its
fixtures already make.)

Runs: the shipped negative control and equivalent pair (sliding mode, cut to tau = 8) and the
equivalent pair relabelled ``expect_equivalent: false`` (an unexpected pass, the negative
control of the outcome banner)."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import mujoco
import pytest
import yaml
from conftest import EXPERIMENTS, absolute_sides
from pages import browser_fixture

from equiv_bench import __version__
from equiv_bench.cli import main

pytestmark = pytest.mark.browser

#: The failure colour of the pages (base.html's --bad) and the pass colour (--ok), as Chromium computes them.
RED, GREEN = "rgb(179, 38, 30)", "rgb(27, 127, 59)"
FIRST_SCREEN = 900  #: px: what a 1280 x 900 window shows without scrolling


def _trimmed(dest: Path, src: str, name: str, **extra: object) -> Path:
    data = absolute_sides(yaml.safe_load((EXPERIMENTS / src).read_text()))
    data.update(name=name, duration={"tau": 8}, **extra)
    path = dest / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    yield from browser_fixture()


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("review")
    root = tmp / "results"
    files = {
        "negative": _trimmed(tmp, "rigid_arm_negative_control.yaml", "negative"),
        "equivalent": _trimmed(tmp, "rigid_arm_sliding_mode.yaml", "equivalent"),
        "unexpected": _trimmed(tmp, "rigid_arm_sliding_mode.yaml", "unexpected", expect_equivalent=False),
    }
    out: dict[str, Path] = {"root": root}
    for key, path in files.items():
        assert main(["run", str(path), "--results", str(root), "--no-progress"]) == 0
        out[key] = next((root / path.stem).glob("2*"))
    return out


def _open(browser: object, page_file: Path, width: int = 1280) -> object:
    page = browser.new_page(viewport={"width": width, "height": FIRST_SCREEN})  # type: ignore[attr-defined]
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(page_file.resolve().as_uri(), wait_until="load")
    page.errors = errors  # type: ignore[attr-defined]
    return page


def _background(page: object, selector: str) -> str:
    return page.eval_on_selector(selector, "e => getComputedStyle(e).backgroundColor")  # type: ignore[attr-defined]


# ------------------------------------------------------------------ the outcome, apart from the physics
def test_negative_control_banner_says_it_passed_and_is_not_a_failure(browser: object, runs: dict[str, Path]) -> None:
    page = _open(browser, runs["negative"] / "report.html")
    banner = page.inner_text("#verdict")  # type: ignore[attr-defined]
    assert banner.startswith("NEGATIVE CONTROL PASSED: not equivalent, as expected"), banner
    assert "physics verdict: NOT EQUIVALENT" in banner and "expected failure" in banner
    colour = _background(page, "#verdict")
    assert colour not in (RED, GREEN), colour
    assert page.get_attribute("#verdict", "data-outcome") == "expected failure"  # type: ignore[attr-defined]
    page.close()  # type: ignore[attr-defined]
    report = json.loads((runs["negative"] / "report.json").read_text())
    assert report["outcome"]["outcome"] == "expected failure" and report["outcome"]["physics"] == "NOT EQUIVALENT"


@pytest.mark.parametrize(("run", "head", "colour"), [("equivalent", "PASSED: equivalent, as expected", GREEN),
                                                    ("unexpected", "UNEXPECTED PASS", RED)])  # fmt: skip
def test_a_pass_is_green_and_a_negative_control_that_passes_is_red(browser: object, runs: dict[str, Path], run: str, head: str, colour: str) -> None:
    page = _open(browser, runs[run] / "report.html")
    assert page.inner_text("#verdict").startswith(head)  # type: ignore[attr-defined]
    assert "physics verdict: EQUIVALENT" in page.inner_text("#verdict")  # type: ignore[attr-defined]
    assert _background(page, "#verdict") == colour
    page.close()  # type: ignore[attr-defined]


# ------------------------------------------------------------------ what was compared, on the first screen
def test_compared_strip_on_the_first_screen(browser: object, runs: dict[str, Path]) -> None:
    page = _open(browser, runs["negative"] / "report.html")
    strip = page.inner_text("#compared")  # type: ignore[attr-defined]
    box = page.locator("#compared").bounding_box()  # type: ignore[attr-defined]
    assert box["y"] + box["height"] <= FIRST_SCREEN, box
    for words in ("FLIGHT ARM (SYSTEM 1)", "moon_arm", "g = 1.640 m/s²", "PROTOTYPE (SYSTEM 2)", "earth_arm_as_built", "g = 9.810 m/s²",
                  f"equiv-bench {__version__}", f"MuJoCo {mujoco.__version__}", "equiv-bench run", "negative.yaml", "time ×0.2156",
                  "sliding_mode", runs["negative"].name):  # fmt: skip
        assert words in strip, (words, strip)
    # The roles keep their colours: the flight arm amber, the prototype blue, whatever its label.
    borders = page.eval_on_selector_all("#compared .sys", "es => es.map(e => getComputedStyle(e).borderLeftColor)")  # type: ignore[attr-defined]
    assert borders == ["rgb(255, 160, 40)", "rgb(40, 150, 255)"], borders
    assert page.errors == []  # type: ignore[attr-defined]
    page.close()  # type: ignore[attr-defined]


# ------------------------------------------------------------------ the reason beside the verdict
def test_reason_beside_the_verdict_and_its_row_highlighted(browser: object, runs: dict[str, Path]) -> None:
    page = _open(browser, runs["negative"] / "report.html")
    reason = page.inner_text("#verdict #reason")  # type: ignore[attr-defined]
    assert reason == "Why: Pi_M2 0.100 -> 0.110 (+10%): M2 of earth_arm_as_built is 139.7 g (+10% as built), the design needs 127.0 g", reason
    rows = page.eval_on_selector_all("tr.differs", "rs => rs.map(r => r.innerText)")  # type: ignore[attr-defined]
    assert any(r.startswith("M2\t") and "139.7 g" in r for r in rows), rows  # the parameter that moved it, in the systems table
    assert any(r.startswith("joint angles") and "\t×1.5" in r and "e+07" in r for r in rows), rows  # the margin column (x tolerance)
    # The plots in the order they decide: the error against the tolerance first.
    alts = page.eval_on_selector_all("figure img", "is => is.map(i => i.alt)")  # type: ignore[attr-defined]
    assert alts[0].startswith("Each channel's running maximum") and alts[1].startswith("The joint angles' difference"), alts[:3]
    page.close()  # type: ignore[attr-defined]
    # Its negative control: an equivalent run gives no reason.
    page = _open(browser, runs["equivalent"] / "report.html")
    assert page.locator("#reason").count() == 0  # type: ignore[attr-defined]
    page.close()  # type: ignore[attr-defined]


# ------------------------------------------------------------------ the index on a phone
def test_index_outcome_visible_at_390_px(browser: object, runs: dict[str, Path]) -> None:
    page = _open(browser, runs["root"] / "index.html", width=390)
    assert page.evaluate("document.documentElement.scrollWidth") <= 390  # type: ignore[attr-defined]
    cells = page.eval_on_selector_all(
        "td.outcome", "cs => cs.map(c => { const b = c.getBoundingClientRect(); return [c.innerText, b.left, b.right, b.width]; })"
    )  # type: ignore[attr-defined]
    texts = [c[0] for c in cells]
    assert texts == ["unexpected pass", "passed", "expected failure"], texts  # newest first
    assert all(left >= 0 and right <= 390 and width > 100 for _, left, right, width in cells), cells
    page.close()  # type: ignore[attr-defined]
    # At 1280 px the outcome is the first column.
    page = _open(browser, runs["root"] / "index.html")
    assert page.inner_text("#runs tr th") == "outcome"  # type: ignore[attr-defined]
    page.close()  # type: ignore[attr-defined]
