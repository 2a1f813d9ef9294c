"""Composing a video frame from the two systems' views: the layout, the caption band, the
overlay (system 2 as a tinted, translucent ghost over system 1) and the difference figures.

Both views are rendered at one nondimensional framing (:mod:`equiv_bench.output.framing`), so
two equivalent systems give the same picture and the ghost lies exactly on the solid; any
disagreement shows as amber (system 1 alone) or blue (system 2 alone) beside the grey where
the two coincide. The difference figures compare the two views as rendered (lossless, before compositing,
captions excluded): the mean absolute difference of their pixels, and the share of the arms'
pixels (either system's moving geometry) covered by exactly one of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

LAYOUTS = ("overlay", "side-by-side")
SOLID_RGB = (255, 160, 40)  #: system 1's tint (amber)
GHOST_RGB = (40, 150, 255)  #: system 2's tint (blue)
SOLID_TINT = 0.6  #: how much of system 1's moving geometry's colour is its tint (the rest: its shading)
GHOST_ALPHA = 0.55  #: the ghost's opacity over system 1
_BAND_RGB = (246, 247, 249)  #: the caption band: light, as the page around it
_TEXT_RGB = (28, 28, 32)
BACKGROUND_RGB = (226, 231, 237)  #: what the views show where no geometry is (light: the arm stands out dark and tinted)
INSET_SCALE = 0.3  #: the difference inset's width over the view's


@dataclass(frozen=True)
class Layout:
    """Where things are in a ``width`` x ``height`` frame: the caption band (``caption`` rows) on
    top, under it one view (``overlay``) or two side by side (``side-by-side``)."""

    kind: str
    width: int  #: of the frame
    height: int  #: of the frame, caption band included
    caption: int  #: height of the caption band

    @classmethod
    def of(cls, kind: str, width: int, height: int) -> Layout:
        caption = 2 * math.ceil(max(36, 0.125 * height) / 2)  # even, for yuv420p
        return cls(kind, width, height, caption)

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)`` of a frame."""
        return self.height, self.width

    @property
    def view_size(self) -> tuple[int, int]:
        """``(width, height)`` of each system's rendered view."""
        width = self.width if self.kind == "overlay" else self.width // 2
        return width, self.height - self.caption

    def view(self, frame: np.ndarray, i: int = 0) -> np.ndarray:
        """View ``i`` of a frame without the caption band: the overlay (``i = 0``), or half ``i``."""
        width = self.view_size[0]
        return frame[self.caption :, i * width : (i + 1) * width]

    half = view


# ------------------------------------------------------------------ captions
@cache
def _font(size: int) -> Any:
    from PIL import ImageFont

    try:
        import matplotlib

        return ImageFont.truetype(str(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"), size)
    except (ImportError, OSError):
        return ImageFont.load_default(size)


def _fit_font(draw: Any, lines: list[str], width: int, size: int) -> Any:
    while size > 6 and max(draw.textlength(s, font=_font(size)) for s in lines) > width:
        size -= 1
    return _font(size)


Line = tuple[str, tuple[int, int, int] | None]  #: a caption line and the colour of its swatch (None: none)


def caption_band(columns: list[list[Line]], layout: Layout) -> np.ndarray:
    """The caption band: one column of lines per view (the overlay: one column across the frame)."""
    from PIL import Image, ImageDraw

    band = Image.new("RGB", (layout.width, layout.caption), _BAND_RGB)
    draw = ImageDraw.Draw(band)
    pad = max(3, layout.caption // 12)
    col_width = layout.width // len(columns)
    for i, lines in enumerate(columns):
        rows = max(len(lines), 1)
        size = max(6, math.floor((layout.caption - 2 * pad) / (1.22 * rows)))
        swatch = round(0.7 * size)
        font = _fit_font(draw, [text for text, _ in lines], col_width - 3 * pad - swatch, size)
        x0, y = i * col_width + pad, pad
        for text, colour in lines:
            x = x0
            if colour is not None:
                top = y + round(0.2 * font.size)
                draw.rectangle([x, top, x + swatch, top + swatch], fill=colour)
            if any(c is not None for _, c in lines):
                x += swatch + pad
            draw.text((x, y), text, fill=_TEXT_RGB, font=font)
            y += round(1.22 * font.size)
        if i:
            draw.line([(i * col_width, 0), (i * col_width, layout.caption)], fill=(150, 150, 160), width=2)
    return np.asarray(band)


# ------------------------------------------------------------------ the views
def _edge(mask: np.ndarray, width: int) -> np.ndarray:
    """The pixels of ``mask`` within ``width`` pixels of its border (4-neighbour erosion)."""
    inner = mask.copy()
    for _ in range(width):
        shrunk = inner.copy()
        shrunk[1:] &= inner[:-1]
        shrunk[:-1] &= inner[1:]
        shrunk[:, 1:] &= inner[:, :-1]
        shrunk[:, :-1] &= inner[:, 1:]
        inner = shrunk
    return mask & ~inner


def overlay(
    solid: np.ndarray,
    ghost: np.ndarray,
    solid_mask: np.ndarray,
    ghost_mask: np.ndarray,
    solid_rgb: tuple[int, int, int] = SOLID_RGB,
    ghost_rgb: tuple[int, int, int] = GHOST_RGB,
) -> np.ndarray:
    """The solid system's view, its moving geometry tinted ``solid_rgb`` (amber; shading kept),
    with the ghost system's moving geometry laid over it tinted ``ghost_rgb`` (blue),
    :data:`GHOST_ALPHA` opaque and outlined. Where the two coincide the colours mix to grey;
    amber or blue alone is where they disagree."""
    out = solid.copy()
    solid_px = solid[solid_mask].astype(np.float32)
    out[solid_mask] = ((1 - SOLID_TINT) * solid_px + SOLID_TINT * np.asarray(solid_rgb, dtype=np.float32) + 0.5).astype(np.uint8)
    tint = np.asarray(ghost_rgb, dtype=np.float32)
    shaded = 0.35 * ghost[ghost_mask].astype(np.float32) + 0.65 * tint
    out[ghost_mask] = ((1 - GHOST_ALPHA) * out[ghost_mask].astype(np.float32) + GHOST_ALPHA * shaded + 0.5).astype(np.uint8)
    out[_edge(ghost_mask, max(1, round(solid.shape[0] / 400)))] = ghost_rgb
    return out


def difference_map(solid_mask: np.ndarray, ghost_mask: np.ndarray, solid_rgb: tuple[int, int, int] = SOLID_RGB,
                   ghost_rgb: tuple[int, int, int] = GHOST_RGB) -> np.ndarray:  # fmt: skip
    """Where the two systems' moving geometry lies: grey where both, the solid's colour where it
    alone is, the ghost's where it alone is (grown by a few pixels, so the shrunk inset keeps
    them), white elsewhere (RGB, the views' size)."""
    out = np.full((*solid_mask.shape, 3), 255, dtype=np.uint8)
    out[solid_mask & ghost_mask] = (150, 150, 150)
    grow = math.ceil(1 / INSET_SCALE)  # a one-pixel sliver must survive the inset's shrinking
    out[_grown(solid_mask & ~ghost_mask, grow)] = solid_rgb
    out[_grown(ghost_mask & ~solid_mask, grow)] = ghost_rgb
    return out


def _grown(mask: np.ndarray, width: int) -> np.ndarray:
    """``mask`` dilated by ``width`` pixels (4-neighbour)."""
    out = mask.copy()
    for _ in range(width):
        grown = out.copy()
        grown[1:] |= out[:-1]
        grown[:-1] |= out[1:]
        grown[:, 1:] |= out[:, :-1]
        grown[:, :-1] |= out[:, 1:]
        out = grown
    return out


def with_inset(frame: np.ndarray, inset: np.ndarray, layout: Layout) -> np.ndarray:
    """``frame`` with ``inset`` shrunk to :data:`INSET_SCALE` of the view's width in the view's lower right corner, framed in dark grey."""
    from PIL import Image

    vw = layout.view_size[0]
    w = max(16, round(INSET_SCALE * vw))
    h = max(8, round(w * inset.shape[0] / inset.shape[1]))
    small = np.asarray(Image.fromarray(inset).resize((w, h), Image.Resampling.BOX))
    out = frame.copy()
    y0, x0 = layout.height - h - 6, layout.width - w - 6
    out[y0 - 2 : y0 + h + 2, x0 - 2 : x0 + w + 2] = (60, 60, 66)
    out[y0 : y0 + h, x0 : x0 + w] = small
    return out


def compose(views: list[np.ndarray], columns: list[list[Line]], layout: Layout) -> np.ndarray:
    """One frame: the caption band over the view(s) side by side."""
    return np.vstack([caption_band(columns, layout), np.hstack(views)])


# ------------------------------------------------------------------ difference figures
@dataclass
class Difference:
    """How the two systems' views (as rendered, before compositing) differ, frame by frame."""

    mean_abs: list[float] = field(default_factory=list)  #: mean |view 1 - view 2| over pixels and channels, 0-255
    exclusive: list[int] = field(default_factory=list)  #: pixels of exactly one system's moving geometry
    union: list[int] = field(default_factory=list)  #: pixels of either system's moving geometry

    def add(self, view1: np.ndarray, view2: np.ndarray, mask1: np.ndarray, mask2: np.ndarray) -> None:
        self.mean_abs.append(float(np.abs(view1.astype(np.int16) - view2.astype(np.int16)).mean()))
        self.exclusive.append(int((mask1 ^ mask2).sum()))
        self.union.append(int((mask1 | mask2).sum()))

    def share(self, k: int) -> float:
        """Frame ``k``'s share of the arms' pixels covered by only one system."""
        return self.exclusive[k] / self.union[k] if self.union[k] else 0.0

    def summary(self) -> dict[str, float]:
        """Means over the clip and the worst frame: the pixel difference (0-255) and the share of
        the arms' pixels covered by only one system."""
        share = [e / u if u else 0.0 for e, u in zip(self.exclusive, self.union, strict=True)]
        return {
            "mean_abs_diff": float(np.mean(self.mean_abs)),
            "worst_frame_mean_abs_diff": float(np.max(self.mean_abs)),
            "arm_pixels_one_system_only": float(sum(self.exclusive) / max(1, sum(self.union))),
            "worst_frame_arm_pixels_one_system_only": float(max(share)),
        }
