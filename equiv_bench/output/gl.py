"""Offscreen OpenGL for the videos: which backend, and one model rendered through one camera.

The backend is ``MUJOCO_GL`` when it is set, else the first of ``egl`` and ``osmesa`` that can
create a context (tried in a subprocess, because a failed PyOpenGL platform cannot be undone
in-process). ``import mujoco`` binds ``mujoco.Renderer`` to the backend ``MUJOCO_GL`` named *at
import time* (glfw when it was unset), so this module does not use ``mujoco.Renderer``: it
creates the chosen backend's ``GLContext`` itself and renders with ``mjr_render``.

A :class:`View` renders each pose twice: the picture, and MuJoCo's segmentation image
(``mjRND_SEGMENT``, flat colours that encode the scene geom, no lighting or shadows), from which
it keeps the mask of the *moving* geometry (geoms and sites of bodies not welded to the world):
the arm, without the floor and the static base. The overlay uses the mask to lay one system
over the other; the videos' difference figures count where the two masks disagree.
"""

from __future__ import annotations

import copy
import importlib
import os
import subprocess
import sys
import warnings
from functools import cache

import mujoco
import numpy as np

from equiv_bench.errors import EquivBenchError
from equiv_bench.output.frames import BACKGROUND_RGB

#: What to install when a backend cannot create a context (Debian package names).
INSTALL_HINTS = {
    "egl": "the Debian packages libegl1 and libgl1-mesa-dri (EGL with Mesa's software renderer)",
    "osmesa": "the Debian package libosmesa6",
    "glfw": "a display (X11 or Wayland) and the glfw Python package; on a headless machine use MUJOCO_GL=egl",
}
_BACKEND_MODULES = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa", "glfw": "mujoco.glfw", "glx": "mujoco.glfw"}
_PROBE = "from {module} import GLContext; c = GLContext(16, 16); c.make_current(); c.free()"


class RenderUnavailableError(EquivBenchError, RuntimeError):
    """No OpenGL context can be created for offscreen rendering."""


# ------------------------------------------------------------------ GL backend
def _short(text: str, limit: int = 110) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: text.rfind(" ", 0, limit)] + " ..."


def _probe(name: str) -> str | None:
    """``None`` if backend ``name`` can create a context in a fresh process, else why not (one line)."""
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {"MUJOCO_GL": name}
    try:
        proc = subprocess.run(
            [sys.executable, "-c", _PROBE.format(module=_BACKEND_MODULES[name])],
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return _short(f"{type(exc).__name__}: {exc}")
    if proc.returncode == 0:
        return None
    lines = [ln.strip() for ln in proc.stderr.splitlines() if ln.strip()]
    return _short(lines[-1] if lines else f"exit status {proc.returncode}")


def _context_class(name: str) -> type:
    """Import backend ``name``'s ``GLContext`` class into this process and create one context."""
    os.environ["MUJOCO_GL"] = name
    module = importlib.import_module(_BACKEND_MODULES[name])
    cls = module.GLContext
    with warnings.catch_warnings():  # GLFW warns once per failed call; the error raised says it all
        warnings.simplefilter("ignore")
        ctx = cls(16, 16)
    ctx.make_current()
    ctx.free()
    return cls


def _unavailable(failures: dict[str, str]) -> RenderUnavailableError:
    tried = "; ".join(f"MUJOCO_GL={k}: {v}" for k, v in failures.items())
    hints = " or ".join(f"{INSTALL_HINTS.get(k, 'a working OpenGL')} (for {k})" for k in failures)
    return RenderUnavailableError(
        f"no OpenGL context for offscreen rendering ({tried}); install {hints}, or set MUJOCO_GL to a working backend"
    )


@cache
def select_backend() -> tuple[str, type]:
    """``(name, GLContext class)`` of the OpenGL backend to render with, chosen once per process.

    An existing ``MUJOCO_GL`` is respected (and only it is tried); otherwise ``egl`` then
    ``osmesa``. Raises :class:`RenderUnavailableError` with what to install when none works.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    if requested:
        if requested not in _BACKEND_MODULES:
            raise RenderUnavailableError(f"MUJOCO_GL={requested!r} cannot render offscreen here; use one of egl, osmesa, glfw")
        if requested in ("glfw", "glx") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RenderUnavailableError(
                f"MUJOCO_GL={requested} needs a display, and there is none; use MUJOCO_GL=egl (Debian: libegl1 libgl1-mesa-dri)"
            )
        try:
            return requested, _context_class(requested)
        except Exception as exc:
            raise _unavailable({requested: _short(f"{type(exc).__name__}: {exc}")}) from None
    # PyOpenGL fixes its platform at first import: when something already chose one, only it can work.
    platform = os.environ.get("PYOPENGL_PLATFORM", "").strip().lower()
    candidates = [platform] if "OpenGL" in sys.modules and platform in ("egl", "osmesa") else ["egl", "osmesa"]
    failures: dict[str, str] = {}
    for name in candidates:
        why = _probe(name)
        if why is None:
            try:
                return name, _context_class(name)
            except Exception as exc:
                why = _short(f"{type(exc).__name__}: {exc}")
        failures[name] = why
    raise _unavailable(failures)


# ------------------------------------------------------------------ one view
ROUND_GEOMS = [int(mujoco.mjtGeom.mjGEOM_SPHERE), int(mujoco.mjtGeom.mjGEOM_CYLINDER), int(mujoco.mjtGeom.mjGEOM_CAPSULE)]
BOX = int(mujoco.mjtGeom.mjGEOM_BOX)


def thicken_boxes(sizes: np.ndarray, factor: float) -> np.ndarray:
    """Box half-sizes ``(n, 3)`` with the two smaller ones times ``factor``, the longest kept: a bar drawn thicker, not longer."""
    out = np.array(sizes, dtype=float, copy=True)
    longest = np.argmax(out, axis=1)
    for i, j in enumerate(longest):
        keep = out[i, j]
        out[i] *= factor
        out[i, j] = keep
    return out


def radius_scale(model: mujoco.MjModel, distance: float, min_radius: float) -> float:
    """Factor (>= 1) on the radii of the round visual geoms (and the cross-sections of the moving
    boxes) so the thinnest cylinder, capsule or bar is at least ``min_radius`` times the camera's
    ``distance`` from what it looks at.

    The camera distance (:class:`~equiv_bench.output.framing.Framing`, one nondimensional
    framing for both systems) and the radii both scale with the system's length, so two
    equivalent systems get the same factor and still look identical; ``min_radius = 0`` draws
    the model's own radii. Only drawing is affected: the run was simulated (and is posed here)
    with the model as written, whose visual geoms carry no mass.
    """
    cyl = np.isin(model.geom_type, ROUND_GEOMS[1:])
    box = (model.geom_type == BOX) & (model.body_weldid[model.geom_bodyid] != 0)
    if min_radius <= 0 or not (cyl.any() or box.any()):
        return 1.0
    thin = [float(model.geom_size[cyl, 0].min())] if cyl.any() else []
    if box.any():
        thin.append(float(np.sort(model.geom_size[box], axis=1)[:, 1].min()))  # a bar's cross-section: its middle half-size
    return max(1.0, min_radius * distance / min(thin))


def moving(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """``(geoms, sites)``: boolean masks of the geoms and sites on bodies that move (not welded to the world)."""
    welded = model.body_weldid == 0
    return ~welded[model.geom_bodyid], ~welded[model.site_bodyid]


class View:
    """One model seen through one free camera, rendered offscreen into its own GL context.

    ``camera`` is in the model's own units; ``fovy`` (degrees) is its vertical field of view.
    :meth:`render` returns the picture and the mask of the moving geometry in it.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        size: tuple[int, int],
        camera: mujoco.MjvCamera,
        fovy: float,
        radius_factor: float,
        shadow_size: int,
        gl_class: type,
    ) -> None:
        self.ctx: mujoco.MjrContext | None = None
        width, height = size
        model = copy.copy(model)  # the drawing settings below are this view's own
        self.model = model
        self.data = mujoco.MjData(model)
        model.geom_size[np.isin(model.geom_type, ROUND_GEOMS), 0] *= radius_factor
        moving_boxes = (model.geom_type == BOX) & (model.body_weldid[model.geom_bodyid] != 0)
        model.geom_size[moving_boxes] = thicken_boxes(model.geom_size[moving_boxes], radius_factor)
        model.vis.global_.fovy = fovy
        model.vis.global_.orthographic = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        model.vis.quality.shadowsize = min(model.vis.quality.shadowsize, shadow_size)
        # Light pictures: a brighter headlight, light planes; the empty background is painted light in render().
        model.vis.headlight.ambient[:] = np.maximum(model.vis.headlight.ambient, 0.35)
        model.vis.headlight.diffuse[:] = np.maximum(model.vis.headlight.diffuse, 0.55)
        planes = model.geom_type == int(mujoco.mjtGeom.mjGEOM_PLANE)
        model.geom_rgba[planes, :3] = np.maximum(model.geom_rgba[planes, :3], 0.78)
        model.geom_matid[planes] = -1
        self.moving_geoms, self.moving_sites = moving(model)
        try:
            with warnings.catch_warnings():  # GLFW warns once per failed call; the error below says it all
                warnings.simplefilter("ignore")
                self.gl = gl_class(width, height)
                self.gl.make_current()
                self.ctx = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.ctx)
        except Exception as exc:  # no usable OpenGL after all (mujoco.FatalError, RuntimeError, ImportError, ...)
            raise RenderUnavailableError(
                f"cannot render with MUJOCO_GL={os.environ.get('MUJOCO_GL', '<unset>')} ({_short(f'{type(exc).__name__}: {exc}')}); "
                "set MUJOCO_GL=egl (Debian: libegl1 libgl1-mesa-dri) or osmesa (Debian: libosmesa6)"
            ) from None
        self.scene = mujoco.MjvScene(model, maxgeom=max(1000, 4 * model.ngeom))
        self.option = mujoco.MjvOption()
        self.camera = camera
        self.rect = mujoco.MjrRect(0, 0, width, height)
        self.rgb = np.empty((height, width, 3), dtype=np.uint8)
        self.seg = np.empty((height, width, 3), dtype=np.uint8)

    def _segment_lut(self) -> np.ndarray:
        """``lut[segment colour]``: whether that scene geom is moving geometry (colour 0: background)."""
        lut = np.zeros(self.scene.ngeom + 1, dtype=bool)
        for i in range(self.scene.ngeom):
            g = self.scene.geoms[i]
            if g.segid < 0:
                continue
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lut[g.segid + 1] = self.moving_geoms[g.objid]
            elif g.objtype == mujoco.mjtObj.mjOBJ_SITE:
                lut[g.segid + 1] = self.moving_sites[g.objid]
        return lut

    def render(self, qpos: np.ndarray, mask: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """``(rgb (h, w, 3) uint8, mask (h, w) bool)`` of the model posed at ``qpos`` (``mask``
        False: the picture only, ``None`` for the mask)."""
        self.data.qpos[:] = qpos
        mujoco.mj_forward(self.model, self.data)
        self.gl.make_current()
        flags = self.scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
        mujoco.mjv_updateScene(self.model, self.data, self.option, None, self.camera, mujoco.mjtCatBit.mjCAT_ALL, self.scene)
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self.rgb, None, self.rect, self.ctx)
        if not mask:
            return np.flipud(self.rgb).copy(), None
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
        mujoco.mjr_render(self.rect, self.scene, self.ctx)
        mujoco.mjr_readPixels(self.seg, None, self.rect, self.ctx)
        seg = self.seg.astype(np.int32)
        ids = seg[..., 0] | (seg[..., 1] << 8) | (seg[..., 2] << 16)
        lut = self._segment_lut()
        rgb = np.flipud(self.rgb).copy()
        rgb[np.flipud(ids == 0)] = BACKGROUND_RGB  # nothing drawn there: the light background
        return rgb, np.flipud(lut[np.clip(ids, 0, len(lut) - 1)]).copy()

    def close(self) -> None:
        if self.ctx is not None:
            self.gl.make_current()
            self.ctx.free()
            self.ctx = None
            self.gl.free()
