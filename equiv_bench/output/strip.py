"""What was compared, on the first screen of every page: the "compared" strip.

Each system is shown in a fixed role with a fixed colour on every page, plot and video: the
**flight arm** (the system the design is for; amber) and the **prototype** (the one built and
tested on the ground; blue). The prototype is the system whose gravity is nearest standard
Earth gravity ``g0 = 9.80665 m/s^2``; when both gravities are equal, system 1 is the flight arm
(the reference) and system 2 the prototype. Beside the two systems the strip gives the scale
factors (prototype over flight arm), the controller, the run id, the command line, the
equiv-bench and MuJoCo versions and links to the neighbouring pages.
"""

from __future__ import annotations

import shlex
from collections.abc import Iterable, Mapping
from typing import Any

from equiv_bench.output.numbers import sig

G0 = 9.80665  #: m/s^2, standard gravity
#: The colour of each role, everywhere (pages, plots, videos): RGB 0-255.
ROLE_RGB: dict[str, tuple[int, int, int]] = {"flight": (255, 160, 40), "prototype": (40, 150, 255)}
#: Darker shades of the role colours for text and lines on a white page (contrast >= 4.5:1).
ROLE_INK: dict[str, str] = {"flight": "#a35a00", "prototype": "#0b5cad"}
ROLE_NAMES = {"flight": "flight arm", "prototype": "prototype"}

#: The command line of the running equiv-bench command (set by :func:`equiv_bench.cli.main`).
ARGV: list[str] | None = None


#: What the strip says for a result written from Python (the API, a test), with no command line.
FROM_PYTHON = "(written from Python: no command line)"


def command_line() -> str:
    """The command as typed, ``equiv-bench run experiments/x.yaml`` (while :func:`equiv_bench.cli.main`
    runs), else :data:`FROM_PYTHON`: the process's own arguments would name another program."""
    if ARGV is None:
        return FROM_PYTHON
    return shlex.join(["equiv-bench", *ARGV])


def roles(gravities: Mapping[str, float]) -> dict[str, str]:
    """``{"system1": "flight" | "prototype", "system2": ...}``: the system nearest Earth gravity is the prototype."""
    g1, g2 = float(gravities["system1"]), float(gravities["system2"])
    if abs(abs(g1) - G0) < abs(abs(g2) - G0):
        return {"system1": "prototype", "system2": "flight"}
    return {"system1": "flight", "system2": "prototype"}


def role_hex(role: str) -> str:
    r, g, b = ROLE_RGB[role]
    return f"#{r:02x}{g:02x}{b:02x}"


def compared(
    systems: Mapping[str, Mapping[str, Any]],
    *,
    scales: Iterable[tuple[str, str]] = (),
    controller: str = "",
    run_id: str = "",
    command: str | None = None,
    versions: Mapping[str, str] | None = None,
    links: Iterable[tuple[str, str]] = (),
) -> dict[str, Any]:
    """The strip's data for the ``compared`` macro of ``base.html``.

    ``systems``: ``{"system1": {"name": ..., "gravity": m/s^2}, "system2": {...}}``; ``scales``:
    ``(quantity, "x0.4063")`` pairs; ``links``: ``(href, text)``."""
    rl = roles({k: v["gravity"] for k, v in systems.items()})
    cards = []
    for label in ("system1", "system2"):
        s = systems[label]
        role = rl[label]
        cards.append(
            {
                "label": label.replace("system", "system "),
                "role": role,
                "role_name": ROLE_NAMES[role],
                "name": s["name"],
                "gravity": f"g = {sig(float(s['gravity']), 4)} m/s²",
                "colour": role_hex(role),
                "ink": ROLE_INK[role],
                "extra": s.get("extra", ""),
            }
        )
    cards.sort(key=lambda c: c["role"] != "flight")  # the flight arm first, always on the left
    v = dict(versions or {})
    return {
        "cards": cards,
        "scales": list(scales),
        "controller": controller,
        "run_id": run_id,
        "command": command_line() if command is None else command,
        "versions": f"equiv-bench {v.get('equiv-bench', '?')}, MuJoCo {v.get('mujoco', '?')}",
        "links": [{"href": h, "text": t} for h, t in links],
    }


def scale_pairs(scale_factors: Mapping[str, Mapping[str, float]], role_of: Mapping[str, str]) -> list[tuple[str, str]]:
    """The named scale factors as ``prototype / flight arm`` (``report.json``'s ``scale_factors``)."""
    key = "system2_over_system1" if role_of["system2"] == "prototype" else "system1_over_system2"
    return [(k, f"×{sig(v, 4)}") for k, v in scale_factors[key].items() if k in ("time", "length", "mass", "torque")]


def versions_now() -> dict[str, str]:
    """equiv-bench's and MuJoCo's versions of this process."""
    import mujoco

    from equiv_bench import __version__

    return {"equiv-bench": __version__, "mujoco": mujoco.__version__}
