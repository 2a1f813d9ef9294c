"""mujoco.sysid's own HTML report, made to open offline at once and to read right.

Two fixes to the page :mod:`mujoco.sysid` builds (its template is the library's, not ours):

* its stylesheet imports web fonts from fonts.googleapis.com; offline, the browser waits for
  that request to fail (8.6 s measured) before drawing. The ``@import`` is removed, so the
  page uses the fonts of its own fallback list;
* its parameter table shows the change against the nominal value relative to
  ``|nominal| + 1e-8``: for a parameter designed at 0 (a friction the design does not have)
  that is a relative change of about 1e9 %. The cell then says the parameter was designed at 0
  (the absolute change beside it stays).
"""

from __future__ import annotations

import re

_REMOTE_IMPORT = re.compile(r"@import\s+url\(\s*['\"]?https?://[^)]*\)\s*;?")
_ROW = re.compile(r"<tr\b.*?</tr>", re.S)
_NOMINAL = re.compile(r'<td class="pt_nominal">\s*([-+0-9.eE]+)\s*</td>')
_PERCENT_CELL = re.compile(r'(<td class="pt_[a-z_]+"[^>]*>)\s*[-+]?[0-9.]+%\s*(</td>)')
DESIGNED_AT_ZERO = "- (designed at 0)"


def offline_report(html: str) -> str:
    """``html`` without remote font imports, and without relative changes of parameters whose nominal is 0."""
    html = _REMOTE_IMPORT.sub("", html)

    def row(m: re.Match[str]) -> str:
        text = m.group(0)
        nominal = _NOMINAL.search(text)
        try:
            zero = nominal is not None and float(nominal.group(1)) == 0.0
        except ValueError:
            zero = False
        return _PERCENT_CELL.sub(lambda c: f"{c.group(1)}{DESIGNED_AT_ZERO}{c.group(2)}", text) if zero else text

    return _ROW.sub(row, html)
