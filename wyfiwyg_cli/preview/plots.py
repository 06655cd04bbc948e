"""The shot sheet: one figure with the map, the altitude profile, the progress curves and every
quantity against its limit, for one plan or several overlaid.

matplotlib's object API only (Figure + the Agg canvas), so no pyplot state is shared between
figures or with a caller; fixed rc settings and metadata keep the files identical for one input.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base.fileio import write_atomic
from wyfiwyg_cli.preview import labels, series
from wyfiwyg_cli.shotfile.types import MAX_COORDINATE_M

FORMATS = ("png", "svg", "pdf")
RC = {"svg.hashsalt": "wyfiwyg", "svg.fonttype": "path", "font.size": 9, "axes.titlesize": 10,
      "axes.grid": True, "grid.alpha": 0.35, "lines.linewidth": 1.3}
PLAN_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
LIMIT = {"color": "#b22222", "linestyle": "--", "linewidth": 1.0}
VERTICAL_LIMIT = {**LIMIT, "linestyle": "-."}  # beside a horizontal one in the same panel
MISSED_COLOUR = "#c62828"  # a keyframe the plan misses beyond the tolerance it was made with
SHEET_SIZE_IN = (18.0, 12.5)
# No timestamps in the files: the same input gives the same bytes.
_METADATA = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None, "ModDate": None}}


def new_figure(size_in: tuple[float, float], dpi: float, layout: str | None = "constrained"):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size_in, dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: Path, fmt: str) -> Path:
    """Write a figure atomically in `fmt`; a PNG is exactly figsize * dpi pixels."""
    import matplotlib

    buf = io.BytesIO()
    with matplotlib.rc_context(RC):
        fig.savefig(buf, format=fmt, dpi=fig.dpi, metadata=_METADATA[fmt])
    return write_atomic(path, buf.getvalue())


def sheet_title(result) -> str:
    """The figures a shot sheet quotes at its top, one line per plan: each speed beside its own limit."""
    s = result.summary
    if "speed_limits_mps" not in s:  # a plan of an older version
        from wyfiwyg_cli.optimiser.metrics import summary_figures

        s = {**summary_figures(result.trajectory, result.shot), **s}
    lim = s["speed_limits_mps"]
    return (f"{result.shot.name}: {result.trajectory.duration:.1f} s, horizontal speed "
            f"{s['max_horizontal_speed_mps']:.1f}/{lim['horizontal']:g}, climb {s['max_ascent_speed_mps']:.1f}/"
            f"{lim['ascent']:g}, descent {s['max_descent_speed_mps']:.1f}/{lim['descent']:g} m/s, "
            f"keyframe error {s['max_position_error_m']:.2f} m / "
            f"{max(s['max_heading_error_deg'], s['max_pitch_error_deg']):.1f}°, force use {s['max_force_use']:.2f}")


def shot_sheet(results, dpi: float = 100):
    """Figure for one PlanResult or several (overlaid in distinct colours, speed colours shared)."""
    import matplotlib

    with matplotlib.rc_context(RC):
        # Fixed margins instead of a layout engine: the sheet's layout never changes, and constrained
        # layout would be half of the drawing time.
        fig = new_figure(SHEET_SIZE_IN, dpi, layout=None)
        # Room for one summary line per plan and the progress panel's keyframe names above it.
        top = 1 - (TITLE_LINE_IN * len(results) + 0.95) / SHEET_SIZE_IN[1]
        grid = fig.add_gridspec(4, 3, width_ratios=[1.35, 1, 1], left=0.045, right=0.99, bottom=0.05, top=top,
                                wspace=0.2, hspace=0.42)
        left = grid[:, 0].subgridspec(3, 1, height_ratios=_left_column(results, top), hspace=0.45)
        ax_map = fig.add_subplot(left[0])
        ax_alt = fig.add_subplot(left[2])
        ax = {name: fig.add_subplot(grid[r, c]) for name, (r, c) in {
            "progress": (0, 1), "speed": (1, 1), "accel": (2, 1), "jerk": (3, 1),
            "heading": (0, 2), "gimbal_yaw": (1, 2), "pitch": (2, 2), "force": (3, 2)}.items()}
        ax_side = fig.add_subplot(left[1])
        for a in (ax_alt, *ax.values()):
            a.sharex(ax_alt)
        vmax = max(float(np.max(r.trajectory.speed)) for r in results) or 1.0
        map_labels, side_labels, side_paths = [], [], []
        for i, r in enumerate(results):
            colour = PLAN_COLOURS[i % len(PLAN_COLOURS)]
            label = _label(r, len(results))
            speed_lines, drawn = _map(ax_map, r, colour, vmax, first=i == 0, many=len(results) > 1)
            map_labels += drawn
            _altitude(ax_alt, r, colour, label)
            drawn_side, path = _side_view(ax_side, r, colour, label if len(results) > 1 else None, first=i == 0)
            side_labels += drawn_side
            side_paths.append(path)
            _progress(ax["progress"], r, colour)
            _kinematics(ax["speed"], ax["accel"], ax["jerk"], r, colour)
            _angles(ax["heading"], ax["gimbal_yaw"], ax["pitch"], r, colour)
            _force(ax["force"], r, colour, first=i == 0)
            for a in (ax_alt, *ax.values()):
                for t in r.trajectory.keyframe_times:
                    a.axvline(t, color=colour, alpha=0.25, linewidth=0.8, zorder=0)
        _decorate(fig, ax_map, ax_alt, ax, results, speed_lines)
        relief = relief_on_map(ax_map, results[0].shot.terrain)
        obstacles = _place_map_labels(ax_map, results, map_labels)
        _map_legend(ax_map, relief, obstacles)
        _decorate_side(ax_side, results, side_labels, side_paths)
        _place_keyframe_names(ax["progress"], results[0])
        _titles(fig, results)
    return fig


TITLE_LINE_IN = 0.2  # the height of one plan's summary line over the sheet
MAP_WIDTH_IN = 5.6  # the map's width on the sheet (its column less the colour bar)
MAP_HEIGHT_IN = (2.6, 5.6)  # its height: as the shot's aspect asks, within these


def _left_column(results, top: float) -> list[float]:
    """Height ratios of the map, the side view and the altitude panel: the map as tall as the shot's
    plan view at the map's width asks (a long road gets a low map, not a strip inside a tall one), the
    rest shared by the two profiles."""
    en = np.concatenate([r.trajectory.position[:, :2] for r in results] + [[[0.0, 0.0]]])
    span = np.ptp(en, axis=0) + 0.16 * max(float(np.ptp(en, axis=0).max()), 1.0)  # the view's margins
    tall = float(np.clip(MAP_WIDTH_IN * span[1] / max(span[0], 1e-9), *MAP_HEIGHT_IN))
    column = (top - 0.05) * SHEET_SIZE_IN[1]
    rest = max(column - tall - 1.2, 2.6) / 2
    return [tall, rest, rest]


def _titles(fig, results) -> None:
    """The summary line of each plan; several are each in their plan's colour and name its file."""
    many = len(results) > 1
    for i, r in enumerate(results):
        text = f"\u25a0 {Path(r.shot.file).name}: {sheet_title(r)}" if many else sheet_title(r)
        fig.text(0.5, 1 - (0.1 + TITLE_LINE_IN * i) / SHEET_SIZE_IN[1], text, ha="center", va="top", fontsize=11,
                 color=PLAN_COLOURS[i % len(PLAN_COLOURS)] if many else "black")


def _label(r, count: int) -> str:
    name = f"{r.shot.name} ({Path(r.shot.file).name})" if count > 1 else r.shot.name
    return f"{name}: {r.trajectory.duration:.1f} s"


def _map(ax, r, colour, vmax: float, first: bool, many: bool = False):
    """Draw one plan on the map; returns its speed-coloured path (for the colour bar) and the labels
    drawn ((annotation, positions to try) pairs, placed once the map's scale is known)."""
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon, Rectangle

    from wyfiwyg_cli.shotfile import scene

    traj, shot = r.trajectory, r.shot
    en = traj.position[:, :2]
    ax.plot(en[:, 0], en[:, 1], color=colour, linewidth=6, alpha=0.3, solid_capstyle="round",
            label=_label(r, 2))
    segments = np.stack([en[:-1], en[1:]], axis=1)
    speed = 0.5 * (traj.speed[:-1] + traj.speed[1:])
    lc = LineCollection(segments, cmap="viridis", norm=_norm(vmax), linewidths=2.2, zorder=3)
    lc.set_array(speed)
    ax.add_collection(lc)

    # Camera direction ticks: about 40 along the shot, a fixed share of the map's size long.
    extent = float(np.ptp(en, axis=0).max()) or 10.0
    length = 0.035 * extent
    pose = traj.at_time(np.linspace(0.0, traj.duration, 41))
    tips = pose.position[:, :2] + length * np.column_stack([np.sin(pose.heading_rad), np.cos(pose.heading_rad)])
    ax.add_collection(LineCollection(np.stack([pose.position[:, :2], tips], axis=1), colors=colour,
                                     linewidths=1.0, alpha=0.8, zorder=4))

    kp = np.array([k.position[:2] for k in shot.keyframes])
    kh = np.array([k.heading_rad for k in shot.keyframes])
    ax.quiver(kp[:, 0], kp[:, 1], np.sin(kh), np.cos(kh), color="black", angles="xy", scale_units="xy",
              scale=1 / (2 * length), width=0.003, zorder=5)
    ax.scatter(kp[:, 0], kp[:, 1], s=40, color=colour, edgecolors="black", zorder=6)
    drawn = _closest_on_map(ax, r, colour if many else None)
    if not first:
        return lc, drawn
    for obj in shot.scene:
        if obj.solid:
            ax.add_patch(Polygon(scene.outline(obj), closed=True, facecolor="#c8a078", edgecolor="#7a5a3a",
                                 alpha=0.6, zorder=1))
            if obj.keep_out and obj.clearance > 0:
                # The volume the path keeps out of: the object grown by its clearance.
                grown = "keep-out: objects grown by their clearance"
                ax.add_patch(Polygon(scene.outline(obj, obj.clearance), closed=True, fill=False, linestyle="--",
                                     edgecolor="#a0522d", linewidth=1.0, zorder=1,
                                     label=grown if grown not in ax.get_legend_handles_labels()[1] else None))
            drawn.append((_map_label(ax, f"{obj.name} ({scene.vertical_range(obj)[1]:g} m)", obj.center,
                                     zorder=2), labels.around(centred=True)))
        elif obj.kind == "point":
            ax.scatter([obj.center[0]], [obj.center[1]], marker="x", color="#7a3a3a", zorder=2)
            drawn.append((_map_label(ax, obj.name, obj.center, zorder=2), labels.around(centred=False)))
        else:
            half = obj.size[0] / 2
            ax.add_artist(Rectangle((-half, -half), 2 * half, 2 * half, fill=False, linestyle=":",
                                   edgecolor="#556b2f", zorder=0))
    from wyfiwyg_cli.optimiser.planner import missed_keyframes

    missed = {m.index: m for m in missed_keyframes(r)}  # named as missed, in red
    drawn += [(_map_label(ax, f"{k.name} ({k.time:.1f} s)" + (f", missed by {missed[k.index].position_m:.1f} m"
                                                             if k.index in missed else ""), k.position, zorder=7,
                          color=MISSED_COLOUR if k.index in missed else "black",
                          bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.7}),
               labels.around(centred=False)) for k in shot.keyframes]
    _limits_on_map(ax, shot.limits, Polygon)
    ax.scatter([0], [0], marker="+", s=80, color="black", zorder=6, label="origin (take-off ground)")
    return lc, drawn


def _closest_on_map(ax, r, plan_colour: str | None = None) -> list:
    """The plan's closest approach to a keep-out object: a cross on the path, a line to the object's
    surface and a label (to be placed with the others); in an overlay (`plan_colour`) the label is in
    its plan's colour and names its file."""
    from wyfiwyg_cli.optimiser import keepout
    from wyfiwyg_cli.shotfile import scene

    found = keepout.closest(r.trajectory, scene.keep_out(r.shot.scene))
    if found is None:
        return []
    near, t = found
    surface = scene.nearest(near.point, [near.object]).point[0]
    ax.plot([near.point[0], surface[0]], [near.point[1], surface[1]], color="#b22222", linewidth=1.0, zorder=5)
    ax.scatter([near.point[0]], [near.point[1]], marker="x", s=50, color="#b22222", zorder=7)
    text = f"closest {near.distance:.2f} m ({near.object.name}, {t:.1f} s)"
    if plan_colour is not None:
        text += f": {Path(r.shot.file).name}"
    return [(_map_label(ax, text, near.point, color=plan_colour or "#b22222", zorder=7),
             labels.around(centred=False))]


def _map_label(ax, text: str, at, **style):
    return ax.annotate(text, at[:2], xytext=(0, 0), textcoords="offset points", fontsize=8, **style)


PATH_MARKS = 120  # points along each path that the map's labels and legend keep clear of


def _place_map_labels(ax, results, drawn) -> tuple[list, list]:
    """Labels clear of each other, of every plan's keyframe markers and path, of the origin and of the
    scene's points, inside the map (so never under the colour bar beside it). Returns the boxes taken
    (markers and labels) and those of the lines (paths and the scene's outlines), for the legend."""
    from wyfiwyg_cli.shotfile import scene

    ax.apply_aspect()  # the scale the labels are measured at
    points = [[0.0, 0.0]] + [k.position[:2] for r in results for k in r.shot.keyframes]
    points += [o.center[:2] for o in results[0].shot.scene if o.kind == "point"]
    markers = labels.marker_boxes(ax, points)
    path = [labels.marker_boxes(ax, _along(r.trajectory.position[:, :2], PATH_MARKS), half_pt=2.0) for r in results]
    # The markers are hard obstacles; the paths and the scene's outlines soft ones (a label over a line is
    # still read).
    outlines = [labels.marker_boxes(ax, _along(np.vstack([o, o[:1]]), 40), half_pt=2.0)
                for o in (scene.outline(obj) for obj in results[0].shot.scene if obj.solid)]
    lines = [b for p in path for b in p] + [b for o in outlines for b in o]
    placed = labels.place(ax.figure, drawn, markers, soft=lines)
    return markers + placed, lines


def _along(en: np.ndarray, count: int) -> np.ndarray:
    """`count` points evenly spaced along a polyline (by its length)."""
    d = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(en, axis=0), axis=1))])
    at = np.linspace(0.0, d[-1], count)
    return np.column_stack([np.interp(at, d, en[:, 0]), np.interp(at, d, en[:, 1])])


LINE_WEIGHT = 0.1  # a legend over a line is worse than a free place, far better than over a marker or a label
_LEGEND_PLACES = ("upper right", "upper left", "lower left", "lower right", "center left", "center right",
                  "upper center", "lower center")


def _map_legend(ax, relief: list, obstacles: tuple[list, list]) -> None:
    """The map's legend (with the relief's entries) in the place that covers the least of the markers
    and labels, then of the lines (matplotlib's "best" knows none of the labels, and covered the origin)."""
    handles, names = ax.get_legend_handles_labels()
    handles += [h for h, _ in relief]
    names += [n for _, n in relief]
    renderer = ax.figure.canvas.get_renderer()
    best = None
    for place in _LEGEND_PLACES:
        legend = ax.legend(handles, names, loc=place, fontsize=8)
        box = legend.get_window_extent(renderer)
        cost = (sum(labels.overlap(box, b) for b in obstacles[0])
                + LINE_WEIGHT * sum(labels.overlap(box, b) for b in obstacles[1]))
        if best is None or cost < best[0]:
            best = (cost, place)
        if cost == 0:
            break
    ax.legend(handles, names, loc=best[1], fontsize=8)


def _limit_polygons(limits) -> list[tuple[str, np.ndarray, dict]]:
    """(label, (K, 2) vertices, line style) of the horizontal limits."""
    out = []
    if limits.fence is not None:
        out.append(("fence", np.asarray(limits.fence, float), LIMIT))
    if limits.max_distance is not None:
        # The 16-gon the optimiser enforces, vertices on the circle.
        theta = 2 * np.pi * np.arange(16) / 16
        gon = limits.max_distance * np.column_stack([np.cos(theta), np.sin(theta)])
        out.append((f"max distance {limits.max_distance:g} m", gon, {**LIMIT, "linestyle": "-."}))
    return out


def _limits_on_map(ax, limits, polygon_cls) -> None:
    # add_artist, not add_patch: limits stay out of the autoscaled view (see _view_limits).
    for label, verts, style in _limit_polygons(limits):
        ax.add_artist(polygon_cls(verts, closed=True, fill=False, label=label, gid="limit", **style))


def _unlabel_unseen_limits(ax) -> None:
    """A limit whose outline the view does not reach (a max distance circle around it all) is drawn
    nowhere: it leaves the legend."""
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    for artist in ax.get_children():
        if artist.get_gid() != "limit":
            continue
        verts = artist.get_xy()
        s = np.linspace(0.0, 1.0, 50)[:, None, None]
        edges = (verts[:-1] + s * (verts[1:] - verts[:-1])).reshape(-1, 2)
        if not ((edges[:, 0] >= x0) & (edges[:, 0] <= x1) & (edges[:, 1] >= y0) & (edges[:, 1] <= y1)).any():
            artist.set_label(f"_{artist.get_label()}")


def _view_limits(ax, results) -> None:
    """Bring a limit into the map's view when that at most doubles it, so a far fence does not
    shrink the shot to a few pixels."""
    lo, hi = ax.dataLim.min, ax.dataLim.max
    size = max(float((hi - lo).max()), 1.0)
    for r in results:
        for _, verts, _ in _limit_polygons(r.shot.limits):
            union = np.maximum(hi, verts.max(axis=0)) - np.minimum(lo, verts.min(axis=0))
            if union.max() <= 2 * size:
                ax.update_datalim(verts)


NAME_ROWS, NAME_ROW_PT = 4, 8.5  # keyframe names over the progress panel: rows of 7 pt text


def _place_keyframe_names(ax, r) -> None:
    """Each keyframe's name over its mark on the progress panel, in the lowest row where it covers no
    other name."""
    from matplotlib.transforms import Bbox

    ax.get_xlim()  # the autoscaled time axis the names are measured on
    names = [(ax.annotate(k.name, (t, 1.0), xycoords=("data", "axes fraction"), xytext=(0, 0),
                          textcoords="offset points", fontsize=7, annotation_clip=False),
              labels.above(NAME_ROWS, NAME_ROW_PT)) for k, t in zip(r.shot.keyframes, r.trajectory.keyframe_times,
                                                                    strict=True)]
    renderer = ax.figure.canvas.get_renderer()
    box = ax.get_window_extent(renderer)
    dpt = ax.figure.dpi / 72
    # The band under the title, a little wider than the panel so the last name may start at its edge.
    band = Bbox([[box.x0 - 30 * dpt, box.y1], [box.x1 + 30 * dpt, box.y1 + (NAME_ROWS * NAME_ROW_PT + 2) * dpt]])
    labels.place(ax.figure, names, area=band)


def _norm(vmax: float):
    from matplotlib.colors import Normalize

    return Normalize(0.0, vmax)


def _altitude(ax, r, colour, label) -> None:
    traj, lim, shot = r.trajectory, r.shot.limits, r.shot
    ax.plot(traj.t, traj.position[:, 2], color=colour, label=label)
    ax.scatter(traj.keyframe_times, [k.position[2] for k in r.shot.keyframes], s=18, color=colour,
               edgecolors="black", zorder=4)
    # With a terrain model the altitude limits are off unless the shot gives them (±MAX_COORDINATE_M).
    lo = lim.min_altitude if abs(lim.min_altitude) < MAX_COORDINATE_M else None
    hi = lim.max_altitude if abs(lim.max_altitude) < MAX_COORDINATE_M else None
    if lo is not None or hi is not None:
        ax.axhspan(traj.position[:, 2].min() if lo is None else lo, traj.position[:, 2].max() if hi is None else hi,
                   color="#2ca02c", alpha=0.06, zorder=0)
    if lo is not None:
        _limit(ax, lo, f"min altitude {lo:g} m")
    if hi is not None:
        _limit(ax, hi, f"max altitude {hi:g} m")
    if shot.terrain is not None:
        from wyfiwyg_cli.optimiser.ground import height_above

        ax.plot(traj.t, height_above(shot, traj.position), color=colour, linestyle=":",
                label="above the ground" if "above the ground" not in ax.get_legend_handles_labels()[1] else None)
        _limit(ax, lim.ground_clearance, f"ground clearance {lim.ground_clearance:g} m", GROUND_LIMIT)
        if lim.max_above_ground is not None:
            _limit(ax, lim.max_above_ground, f"max above ground {lim.max_above_ground:g} m", GROUND_LIMIT)


GROUND_COLOUR = "#8b6b4a"
CLEARANCE_COLOUR = "#d9534f"
GROUND_LIMIT = {**LIMIT, "color": GROUND_COLOUR, "linestyle": ":"}


def relief_on_map(ax, terrain) -> list:
    """The model's hillshade and contours under the map's view; returns the legend's (handle, label)
    pairs for them (none without a model)."""
    if terrain is None:
        return []
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from wyfiwyg_cli.preview.relief import relief

    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    found = relief(terrain, x0, x1, y0, y1)
    if found is None:
        return []
    extent = (found.east[0], found.east[-1], found.north[0], found.north[-1])
    ax.imshow(found.shade, cmap="gray", vmin=0.0, vmax=1.0, extent=extent, origin="lower", alpha=0.5,
              interpolation="bilinear", zorder=-3)
    levels = found.levels
    if len(levels):
        ax.contour(found.east, found.north, found.heights, levels=levels, colors=GROUND_COLOUR, linewidths=0.5,
                   alpha=0.7, zorder=-2)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    name = _model_name(terrain)
    return [(Patch(facecolor="0.6", edgecolor="none", alpha=0.55), f"relief: {name}"),
            (Line2D([], [], color=GROUND_COLOUR, linewidth=0.5),
             f"contours every {found.contour_step:g} m ({found.heights.min():.0f}-{found.heights.max():.0f} m AMSL)")]


def _model_name(terrain) -> str:
    return Path(terrain.source).name if terrain.source is not None else terrain.description


def _side_view(ax, r, colour, label, first: bool) -> list:
    """Height along the horizontal path, the ground under it (filled for the first plan), the clearance
    band, the keep-out objects passed; returns the first plan's keyframe labels (placed later) and the
    path as drawn."""
    from matplotlib.patches import Rectangle

    from wyfiwyg_cli.preview.profile import side_view

    prof = side_view(r)
    path = np.column_stack([prof.distance, prof.height])
    ax.plot(prof.distance, prof.height, color=colour, label=label)
    if first:
        floor = float(min(prof.ground.min(), prof.height.min()))
        span = max(float(max(prof.height.max(), prof.ground.max()) - floor), 1.0)
        floor -= 0.15 * span
        ground = (f"ground under the path ({prof.model})" if prof.model
                  else "ground (flat at the take-off point: no terrain model)")
        ax.fill_between(prof.distance, floor, prof.ground, color=GROUND_COLOUR, alpha=0.45, linewidth=0,
                        label=ground)
        ax.plot(prof.distance, prof.ground, color=GROUND_COLOUR, linewidth=1.0)
        if prof.clearance is not None:
            ax.fill_between(prof.distance, prof.ground, prof.ground + prof.clearance, color=CLEARANCE_COLOUR,
                            alpha=0.18, linewidth=0, label=f"ground clearance {prof.clearance:g} m")
        ax.set_ylim(bottom=floor)
        for obj in prof.passed:
            width = max(obj.end - obj.start, 0.5)
            ax.add_patch(Rectangle((obj.start, obj.bottom), width, obj.top - obj.bottom, facecolor="#c8a078",
                                   edgecolor="#7a5a3a", alpha=0.7, zorder=2,
                                   label=_once(ax, "keep-out objects passed over")))
            if obj.clearance > 0:
                ax.plot([obj.start, obj.start + width], [obj.top + obj.clearance] * 2, color="#a0522d",
                        linestyle="--", linewidth=1.0, zorder=2)
    else:
        ax.plot(prof.distance, prof.ground, color=colour, linewidth=0.8, linestyle="--")
    ax.scatter(prof.keyframe_distance, prof.keyframe_height, s=18, color=colour, edgecolors="black", zorder=4)
    if not first:
        return [], path
    where = "above ground" if prof.amsl else "above the take-off ground"
    return [(ax.annotate(f"{k.name}: {agl:.0f} m {where}", (d, h), xytext=(0, 0), textcoords="offset points",
                         fontsize=7, zorder=6, bbox={"boxstyle": "round,pad=0.15", "fc": "white", "alpha": 0.7}),
             labels.around(centred=False))
            for k, d, h, agl in zip(r.shot.keyframes, prof.keyframe_distance, prof.keyframe_height,
                                    prof.keyframe_above_ground, strict=True)], path


def _once(ax, label: str) -> str | None:
    """A legend label for the first artist that carries it."""
    return None if label in ax.get_legend_handles_labels()[1] else label


def _decorate_side(ax, results, drawn, paths) -> None:
    """Titles, then the keyframe labels clear of the markers and (softly) of the paths, then the legend
    in the upper or lower corner that covers fewer of them."""
    amsl = results[0].shot.terrain is not None
    ax.set(xlabel="distance along the path (horizontal) [m]", ylabel="height AMSL [m]" if amsl else "height up [m]",
           title="side view: height along the path over the ground under it"
           + (" (band: ground clearance)" if amsl else ""))
    ax.get_xlim()  # the autoscaled view the labels are measured in
    marks = labels.marker_boxes(ax, [ann.xy for ann, _ in drawn])
    soft = [b for p in paths for b in labels.marker_boxes(ax, _along(p, PATH_MARKS), half_pt=2.0)]
    placed = labels.place(ax.figure, drawn, marks, soft=soft)
    renderer = ax.figure.canvas.get_renderer()
    best = None
    for place in ("upper left", "upper right", "lower right", "lower left"):
        box = ax.legend(loc=place, fontsize=7).get_window_extent(renderer)
        cost = (sum(labels.overlap(box, b) for b in placed + marks)
                + LINE_WEIGHT * sum(labels.overlap(box, b) for b in soft))
        if best is None or cost < best[0]:
            best = (cost, place)
    ax.legend(loc=best[1], fontsize=7)


def _limit(ax, value: float, label: str, style=LIMIT) -> None:
    """A limit line with its legend label, drawn once however many overlaid plans share it (the label
    quotes the value, so a plan with another limit gets its own line)."""
    if label not in (line.get_label() for line in ax.lines):
        ax.axhline(value, label=label, **style)


def _progress(ax, r, colour) -> None:
    traj = r.trajectory
    path, turn = series.path_progress(traj), series.turn_progress(traj)
    ax.plot(traj.t, path, color=colour, linestyle="-")
    ax.plot(traj.t, turn, color=colour, linestyle="--")
    at = np.searchsorted(traj.t, traj.keyframe_times).clip(0, traj.stages)
    ax.scatter(traj.keyframe_times, path[at], s=16, color=colour, edgecolors="black", zorder=4)
    ax.scatter(traj.keyframe_times, turn[at], s=16, marker="s", color=colour, edgecolors="black", zorder=4)


def _kinematics(ax_v, ax_a, ax_j, r, colour) -> None:
    traj, veh = r.trajectory, r.shot.vehicle
    ax_v.plot(traj.t, np.linalg.norm(traj.velocity[:, :2], axis=1), color=colour)
    ax_v.plot(traj.t, traj.velocity[:, 2], color=colour, linestyle=":")
    _limit(ax_v, veh.max_horizontal_speed, f"max horizontal {veh.max_horizontal_speed:g} m/s")
    _limit(ax_v, veh.max_ascent_speed, f"max climb {veh.max_ascent_speed:g} m/s", VERTICAL_LIMIT)
    _limit(ax_v, -veh.max_descent_speed, f"max descent {veh.max_descent_speed:g} m/s", VERTICAL_LIMIT)
    acc = traj.acceleration
    edges = traj.t
    ax_a.stairs(np.linalg.norm(acc[:, :2], axis=1), edges, color=colour, baseline=None)
    ax_a.stairs(acc[:, 2], edges, color=colour, linestyle=":", baseline=None)
    horizontal, down, up = series.acceleration_limits(veh)
    _limit(ax_a, horizontal, f"max horizontal {horizontal:.1f} m/s²")
    _limit(ax_a, up, f"max upward {up:.1f} m/s²", VERTICAL_LIMIT)
    _limit(ax_a, down, f"max downward {-down:.1f} m/s²", VERTICAL_LIMIT)
    if traj.stages > 1:
        ax_j.plot(traj.t[1:-1], np.linalg.norm(traj.jerk, axis=1), color=colour)


def _angles(ax_h, ax_g, ax_p, r, colour) -> None:
    traj, veh = r.trajectory, r.shot.vehicle
    deg = np.degrees
    ax_h.plot(traj.t, deg(traj.heading_rad), color=colour)
    ax_h.plot(traj.t, deg(traj.body_heading_rad), color=colour, linestyle=":")
    ax_h.scatter(traj.keyframe_times, deg([k.heading_rad for k in r.shot.keyframes]), s=16, color=colour,
                 edgecolors="black", zorder=4)
    gimbal_yaw = deg(traj.gimbal_yaw_rad)
    ax_g.plot(traj.t, gimbal_yaw, color=colour)
    lo, hi = np.degrees(veh.gimbal_yaw_range)
    if lo == hi:
        _limit(ax_g, lo, f"no gimbal yaw axis ({lo:.0f}°)")
    else:
        _limit(ax_g, lo, f"gimbal yaw min {lo:.0f}°")
        _limit(ax_g, hi, f"gimbal yaw max {hi:.0f}°")
    # A gimbal without a yaw axis has a zero range: keep a readable span instead of rounding noise
    # (the current limits hold the plans drawn before).
    bottom, top = ax_g.get_ylim()
    ax_g.set_ylim(min(lo, gimbal_yaw.min(), bottom) - 5, max(hi, gimbal_yaw.max(), top) + 5)
    ax_p.plot(traj.t, deg(traj.pitch_rad), color=colour)
    ax_p.scatter(traj.keyframe_times, deg([k.pitch_rad for k in r.shot.keyframes]), s=16, color=colour,
                 edgecolors="black", zorder=4)
    lo, hi = np.degrees(veh.gimbal_pitch_range)
    _limit(ax_p, lo, f"gimbal pitch min {lo:.0f}°")
    _limit(ax_p, hi, f"gimbal pitch max {hi:.0f}°")


_USE_STYLES = ("-", ":", "--", "-.", (0, (5, 1, 1, 1, 1, 1)))


def _force(ax, r, colour, first: bool) -> None:
    use = series.force_use(r.trajectory, r.shot.vehicle)
    for (name, values), style in zip(use.items(), _USE_STYLES, strict=True):
        ax.stairs(values, r.trajectory.t, color=colour, linestyle=style, baseline=None,
                  label=name if first else None)
    _limit(ax, 1.0, "bound (use 1)")


def _decorate(fig, ax_map, ax_alt, ax, results, speed_lines) -> None:
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    ax_map.set_aspect("equal", adjustable="datalim")
    _view_limits(ax_map, results)
    ax_map.margins(0.08)
    ax_map.autoscale_view()
    ax_map.set(xlabel="east [m]", ylabel="north [m]",
               title="map: path coloured by speed, camera direction ticks, keyframes (asked heading arrows)")
    fig.colorbar(speed_lines, ax=ax_map, label="speed [m/s]", shrink=0.8, pad=0.01)
    ax_map.apply_aspect()
    _unlabel_unseen_limits(ax_map)
    ax_alt.set(ylabel="altitude up [m]", xlabel="time [s]", title="altitude (band: limits)")
    ax["progress"].set(ylabel="fraction [0-1]", ylim=(-0.03, 1.03))
    # The keyframes' names go in rows between the panel and its title (see _place_keyframe_names).
    ax["progress"].set_title("progress: path length (solid), camera turn (dashed)",
                             pad=NAME_ROWS * NAME_ROW_PT + 2 * labels.PAD_PT)
    times = results[0].trajectory.keyframe_times
    ax["progress"].secondary_xaxis("top").set_xticks(times, [""] * len(times))
    ax["speed"].set(ylabel="speed [m/s]", title="speed: horizontal (solid), vertical (dotted)")
    ax["accel"].set(ylabel="acceleration [m/s²]", title="acceleration: horizontal (solid), vertical (dotted)")
    ax["jerk"].set(ylabel="|jerk| [m/s³]", xlabel="time [s]", title="jerk (no bound in the model)")
    ax["heading"].set(ylabel="heading [deg cw from N]", title="camera heading (solid), body heading (dotted)")
    # The curve stays continuous through turns; its ticks read as compass headings, as the contact sheet's.
    ax["heading"].yaxis.set_major_locator(MaxNLocator(steps=[1, 2, 3, 6, 9, 10], integer=True))
    ax["heading"].yaxis.set_major_formatter(FuncFormatter(lambda y, _: series.compass_text(y)))
    ax["gimbal_yaw"].set(ylabel="gimbal yaw [deg]", title="gimbal yaw relative to body (range dashed)")
    ax["pitch"].set(ylabel="pitch [deg]", title="camera pitch (gimbal range dashed)")
    # Room above the bound for the legend, where no use curve goes.
    ax["force"].set(ylabel="use [|u-mid| / half-range]", xlabel="time [s]", ylim=(0, 1.45),
                    title="input use (1 = bound touched)")
    for name in ("speed", "accel", "gimbal_yaw", "pitch", "force"):
        ax[name].legend(loc="best", fontsize=7, ncol=3 if name == "force" else 1)
    ax_alt.legend(loc="best", fontsize=8)
