"""Pictures of the table: a pluggable scene renderer.

The default, :class:`SvgSceneRenderer`, draws the objects from their features (colour,
shape, size) as a clean SVG. A renderer of the physics world (a camera picture of the
simulated table) can be passed to the app instead: anything with the
:class:`SceneRenderer` interface.
"""

from __future__ import annotations

import base64
import hashlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from html import escape
from typing import Protocol, runtime_checkable

from langboot.tasks.objects import TableObject

#: Fill colours of the paper's colour values; any other value gets a colour from its name.
COLOR_FILLS: Mapping[str, str] = {
    "green1": "#2e8b57",
    "green2": "#8fd16a",
    "yellow": "#f2c913",
    "blue": "#2f6fd0",
    "red": "#d0412f",
}
#: Half-widths (px) of the paper's size values; other values are placed by their rank.
SIZE_RADII: Mapping[str, float] = {"small": 18.0, "medium": 27.0, "big": 38.0}


@dataclass(frozen=True)
class SceneImage:
    """A picture of the table: its media type, bytes and a text alternative."""

    media_type: str
    data: bytes
    alt: str

    def data_url(self) -> str:
        """The image as a ``data:`` URL (base64)."""
        return f"data:{self.media_type};base64,{base64.b64encode(self.data).decode('ascii')}"


@runtime_checkable
class SceneRenderer(Protocol):
    """Draws the objects on the table; ``highlight`` marks the object the robot acts on."""

    name: str

    def render(
        self,
        objects: Sequence[TableObject],
        values: Mapping[str, Sequence[str]],
        *,
        highlight: int | None = None,
        action: str | None = None,
    ) -> SceneImage:
        """Draw ``objects``; ``highlight`` (an index) marks the object ``action`` is done on."""
        ...


def _fill(color: str) -> str:
    if color in COLOR_FILLS:
        return COLOR_FILLS[color]
    h = int(hashlib.sha256(color.encode()).hexdigest()[:6], 16)
    return f"hsl({h % 360}, 55%, 50%)"


def _radius(size: str, sizes: Sequence[str]) -> float:
    if size in SIZE_RADII:
        return SIZE_RADII[size]
    rank = sizes.index(size) if size in sizes else 0
    return 16.0 + 22.0 * rank / max(1, len(sizes) - 1)


class SvgSceneRenderer:
    """The table seen from the front: one drawn object per slot, with its name below."""

    name = "svg"
    slot = 110
    height = 190

    def render(
        self,
        objects: Sequence[TableObject],
        values: Mapping[str, Sequence[str]],
        *,
        highlight: int | None = None,
        action: str | None = None,
    ) -> SceneImage:
        """Draw ``objects`` as an SVG picture; ``highlight`` marks the object ``action`` is done on."""
        n = max(1, len(objects))
        width = self.slot * n + 20
        base = 120  # the table top, where objects stand
        parts = [
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{self.height}" '
            f'viewBox="0 0 {width} {self.height}" role="img" aria-labelledby="scene-title" '
            'font-family="Helvetica, Arial, sans-serif">',
            f"<title id=\"scene-title\">{escape(self._alt(objects, highlight, action))}</title>",
            f'<rect x="0" y="{base}" width="{width}" height="{self.height - base}" fill="#d8c3a5"/>',
            f'<rect x="0" y="{base}" width="{width}" height="4" fill="#b39b7c"/>',
        ]
        sizes = tuple(values.get("Size", ()))
        for i, obj in enumerate(objects):
            feats = dict(obj.features)
            cx = 10 + self.slot * i + self.slot / 2
            r = _radius(feats.get("Size", ""), sizes)
            fill = _fill(feats.get("Color", ""))
            cls = ' class="chosen"' if i == highlight else ""
            parts.append(f'<g{cls}><title>{i + 1}: {escape(str(obj))}</title>')
            if i == highlight:
                parts.append(f'<ellipse cx="{cx}" cy="{base + 3}" rx="{r + 12}" ry="8" fill="#ff7f0e" opacity="0.6"/>')
            if feats.get("Shape") == "circle":
                parts.append(f'<circle cx="{cx}" cy="{base - r}" r="{r}" fill="{fill}" stroke="#333" '
                             'stroke-width="1.5"/>')
                parts.append(f'<circle cx="{cx - r / 3}" cy="{base - r * 1.35}" r="{r / 5}" fill="white" '
                             'opacity="0.45"/>')
            elif feats.get("Shape") == "box":
                parts.append(f'<rect x="{cx - r}" y="{base - 2 * r}" width="{2 * r}" height="{2 * r}" '
                             f'fill="{fill}" stroke="#333" stroke-width="1.5"/>')
                parts.append(f'<polygon points="{cx - r},{base - 2 * r} {cx - r + r / 3},{base - 2 * r - r / 3} '
                             f'{cx + r + r / 3},{base - 2 * r - r / 3} {cx + r},{base - 2 * r}" fill="{fill}" '
                             'stroke="#333" stroke-width="1" opacity="0.8"/>')
            else:  # a shape without a drawing of its own: a rounded block
                parts.append(f'<rect x="{cx - r}" y="{base - 2 * r}" width="{2 * r}" height="{2 * r}" rx="{r / 2}" '
                             f'fill="{fill}" stroke="#333" stroke-width="1.5"/>')
            parts.append(f'<text x="{cx}" y="{base + 28}" font-size="12" text-anchor="middle" fill="#222">'
                         f"{i + 1}: {escape(feats.get('Color', ''))}</text>")
            parts.append(f'<text x="{cx}" y="{base + 44}" font-size="12" text-anchor="middle" fill="#222">'
                         f"{escape(feats.get('Size', ''))} {escape(feats.get('Shape', ''))}</text>")
            if i == highlight and action:
                parts.append(f'<text x="{cx}" y="18" font-size="14" font-weight="bold" text-anchor="middle" '
                             f'fill="#b35900">{escape(action)} \u2193</text>')
            parts.append("</g>")
        if not objects:
            parts.append(f'<text x="{width / 2}" y="{base / 2}" font-size="13" text-anchor="middle" fill="#555">'
                         "the table is empty</text>")
        parts.append("</svg>")
        return SceneImage("image/svg+xml", "\n".join(parts).encode("utf-8"),
                          self._alt(objects, highlight, action))

    @staticmethod
    def _alt(objects: Sequence[TableObject], highlight: int | None, action: str | None) -> str:
        if not objects:
            return "An empty table."
        names = "; ".join(f"{i + 1}: {o}" for i, o in enumerate(objects))
        text = f"A table with {len(objects)} object{'s' if len(objects) != 1 else ''}: {names}."
        if highlight is not None and 0 <= highlight < len(objects):
            text += f" The robot will {action or 'act on'} object {highlight + 1} ({objects[highlight]})."
        return text
