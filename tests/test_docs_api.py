"""docs/api.md is executed: every ```python block, in order, in one namespace, in a fresh folder."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest
from conftest import ROOT

API_DOC = ROOT / "docs" / "api.md"


def python_blocks(markdown: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", markdown, flags=re.DOTALL | re.MULTILINE)


def test_docs_api_has_the_worked_example() -> None:
    blocks = python_blocks(API_DOC.read_text())
    assert len(blocks) >= 8
    text = "\n".join(blocks)
    for name in (
        "make_system",
        "design",
        "make_experiment",
        "run",
        "write",
        "assert_equivalent",
        "sweep",
        "scale_mjcf",
        "paired_environments",
    ):
        assert f".{name}(" in text, name


@pytest.mark.slow
def test_every_python_block_of_docs_api_runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": "docs_api"}
    for i, block in enumerate(python_blocks(API_DOC.read_text()), start=1):
        out = io.StringIO()
        try:
            with contextlib.redirect_stdout(out):
                exec(compile(block, f"docs/api.md block {i}", "exec"), namespace)
        except Exception as exc:
            first = block.strip().splitlines()[0]
            raise AssertionError(f"docs/api.md block {i} ({first!r}) failed: {type(exc).__name__}: {exc}\n{out.getvalue()}") from exc


@pytest.mark.slow
def test_the_readme_python_block_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    """The README's Python example, from the repository root (its paths are the repository's)."""
    monkeypatch.chdir(ROOT)
    blocks = python_blocks((ROOT / "README.md").read_text())
    assert blocks
    namespace: dict[str, object] = {"__name__": "readme"}
    with contextlib.redirect_stdout(io.StringIO()):
        for block in blocks:
            exec(compile(block, "README.md", "exec"), namespace)
