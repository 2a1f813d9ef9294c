"""Progress bars on stderr for long work (runs, sweeps, sensitivity, identification, rendering).

One look for every command: tqdm on stderr (stdout stays for results and ``--json``), the count
rounded (batched runs advance by fractions), hidden when ``enabled`` is false (``--no-progress``).
"""

from __future__ import annotations

import sys
from typing import Any

#: tqdm's default bar with the count rounded (batched runs report fractions as they advance).
BAR_FORMAT = "{l_bar}{bar}| {n:.0f}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}{postfix}]"


def progress_bar(total: float | None, desc: str, enabled: bool, *, unit: str = "run", **options: Any) -> Any:
    """A tqdm bar of ``total`` ``unit``s on stderr (a context manager; ``bar.update(n)`` advances it)."""
    from tqdm import tqdm

    class Bar(tqdm):  # type: ignore[misc, type-arg]
        """Never past its total: fractional advances of batched runs add up to it only to rounding."""

        def update(self, n: float | None = 1) -> bool | None:
            if self.total is not None and n is not None:
                n = min(n, self.total - self.n)
            return super().update(n)

    if total is not None and "unit_scale" not in options:
        options.setdefault("bar_format", BAR_FORMAT)
    return Bar(total=total, desc=desc, unit=unit, file=sys.stderr, disable=not enabled, dynamic_ncols=True, **options)
