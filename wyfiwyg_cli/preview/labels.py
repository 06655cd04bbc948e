"""Text labels on a plot placed so that none covers another, a marker or another obstacle, and each
stays inside its area: a label tries offsets from its anchor, nearest first, and keeps the first free
one (the least covered one when none is free). Measured with the figure's renderer, in display units."""

from __future__ import annotations

RINGS_PT = (6.0, 15.0, 26.0, 42.0, 60.0)  # distances tried from the anchor, points
LEADER_PT = 30.0  # a label placed farther than this from its anchor gets a thin line to it
# Up-right first (where a label is read as belonging to its point), then the other diagonals, the sides.
_DIRECTIONS = ((1, 1), (1, -1), (-1, 1), (-1, -1), (1, 0), (-1, 0), (0, 1), (0, -1))
_H_ALIGN = {1: "left", 0: "center", -1: "right"}
_V_ALIGN = {1: "bottom", 0: "center", -1: "top"}
PAD_PT = 2.0  # free space kept around a label (its rounded box reaches 0.2 em beyond the text)
MARKER_PT = 4.0  # half-size of the square a marker is kept clear of
_OUTSIDE_WEIGHT = 10.0  # a label reaching out of its area is worse than one covering another
_SOFT_WEIGHT = 1.0  # a label over a soft obstacle (a line) is worse than a free one, better than over a label
_FAR_WEIGHT = 0.001  # of a label's area per point of distance: a near free place before a far one


def around(centred: bool) -> list[tuple[tuple[float, float], str, str]]:
    """(offset in points, horizontal, vertical alignment) to try, in order, for a label of a point; a
    `centred` label (naming an area, say a building) tries its anchor first."""
    out = [((0.0, 0.0), "center", "center")] if centred else []
    for r in RINGS_PT:
        out += [((dx * r, dy * r), _H_ALIGN[dx], _V_ALIGN[dy]) for dx, dy in _DIRECTIONS]
    return out


def above(rows: int, row_pt: float) -> list[tuple[tuple[float, float], str, str]]:
    """Offsets for a label over a mark on a line (a time axis): starting at the mark, in the first
    free row up, then ending at it."""
    return [((0.0, PAD_PT + row * row_pt), ha, "bottom") for ha in ("left", "right") for row in range(rows)]


def marker_boxes(ax, points, half_pt: float = MARKER_PT) -> list:
    """Display boxes (`half_pt` points a side from the centre) around data points (N, 2) of `ax` that
    labels keep clear of."""
    import numpy as np
    from matplotlib.transforms import Bbox

    half = half_pt * ax.figure.dpi / 72
    xy = ax.transData.transform(np.asarray(points, float).reshape(-1, 2))
    return [Bbox([[x - half, y - half], [x + half, y + half]]) for x, y in xy]


def place(fig, labels, obstacles=(), area=None, soft=()) -> list:
    """Move each annotation of `labels` ((annotation, candidate positions) pairs, most important first;
    offsets in points from the anchor) to its first position clear of the labels placed before it and
    of the display boxes `obstacles`, inside the display box `area` (by default the annotation's axes);
    covering a box of `soft` (points along a line) is allowed where nothing better is free. A label
    put far from its anchor gets a leader line. The axes' transforms must be final (aspect applied).
    Returns the boxes of the labels placed."""
    renderer = fig.canvas.get_renderer()
    pad = PAD_PT * fig.dpi / 72
    taken, placed = list(obstacles), []
    for ann, options in labels:
        inside = area if area is not None else ann.axes.get_window_extent(renderer)
        best = None
        for offset, ha, va in options:
            _move(ann, offset, ha, va)
            box = ann.get_window_extent(renderer).padded(pad)
            cost = (_OUTSIDE_WEIGHT * (_area(box) - overlap(box, inside)) + sum(overlap(box, b) for b in taken)
                    + _SOFT_WEIGHT * sum(overlap(box, b) for b in soft))
            if cost > 0:  # once anything is covered, a nearer place is worth a little of it
                cost += _FAR_WEIGHT * _area(box) * max(abs(offset[0]), abs(offset[1]))
            if best is None or cost < best[0]:
                best = (cost, offset, ha, va, box)
            if cost == 0:
                break
        _, offset, ha, va, box = best
        _move(ann, offset, ha, va)
        if max(abs(offset[0]), abs(offset[1])) > LEADER_PT and ann.xycoords == "data":
            _leader(ann, offset)
        taken.append(box)
        placed.append(box)
    return placed


def _leader(ann, offset) -> None:
    """A thin line from a label's anchor to the label (a collection kept out of the data limits, not a
    text or a data line: nothing else measures or scales to it)."""
    from matplotlib.collections import LineCollection

    ax = ann.axes
    start = ax.transData.transform(ann.xy)
    end = ax.transData.inverted().transform([start[0] + offset[0] * ax.figure.dpi / 72,
                                            start[1] + offset[1] * ax.figure.dpi / 72])
    ax.add_collection(LineCollection([[ann.xy, end]], colors="0.35", linewidths=0.6, zorder=ann.get_zorder() - 0.5),
                      autolim=False)


def _move(ann, offset, ha: str, va: str) -> None:
    ann.xyann = offset
    ann.set_horizontalalignment(ha)
    ann.set_verticalalignment(va)


def _area(b) -> float:
    return max(b.width, 0.0) * max(b.height, 0.0)


def overlap(a, b) -> float:
    """The area two display boxes share."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0
