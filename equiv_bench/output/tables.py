"""Plain-text tables for the terminal, and JSON output with a trailing newline."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from equiv_bench.files import json_text


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """Left-aligned columns, numbers written with 6 significant digits."""

    def cell(x: Any) -> str:
        if isinstance(x, float):
            return f"{x:.6g}"
        return str(x)

    text = [[cell(x) for x in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in text)) if text else len(h) for i, h in enumerate(headers)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in text]
    return "\n".join(lines)


def print_json(data: Any) -> None:
    sys.stdout.write(json_text(data))
