"""The keyframe contact sheet: for each keyframe, the frame the user asked for beside the frame the
trajectory delivers at that keyframe's time, with the errors between them."""

from __future__ import annotations

import math

import numpy as np

from wyfiwyg_cli.preview import profile
from wyfiwyg_cli.preview.camera import TARGET, Marker, SceneRenderer, View

FRAME_WIDTH = 480  # px per rendered frame
TITLE_PX = 34  # room for the two title lines above each frame


def keyframe_views(result) -> list[tuple[View, View, tuple[Marker, ...]]]:
    """(asked, delivered, markers) per keyframe; a look_at target is marked in both frames."""
    traj = result.trajectory
    pose = traj.at_time(np.asarray(traj.keyframe_times, float))
    out = []
    for i, k in enumerate(result.shot.keyframes):
        asked = View(np.asarray(k.position, float), float(k.heading_rad), float(k.pitch_rad))
        delivered = View(pose.position[i], float(pose.heading_rad[i]), float(pose.pitch_rad[i]))
        markers = (Marker("look_at", np.asarray(k.look_at, float), TARGET),) if k.look_at is not None else ()
        out.append((asked, delivered, markers))
    return out


def render_keyframes(result, width: int = FRAME_WIDTH) -> list[tuple[np.ndarray, np.ndarray]]:
    """(asked image, delivered image) per keyframe."""
    renderer = SceneRenderer.for_plan(result, width)
    return [(renderer.render(a, m), renderer.render(d, m)) for a, d, m in keyframe_views(result)]


def contact_sheet(result, width: int = FRAME_WIDTH, dpi: float = 100):
    """Figure: rows of (asked | delivered) pairs, two pairs a row when there are more than three."""
    import matplotlib

    from wyfiwyg_cli.optimiser.metrics import keyframe_errors
    from wyfiwyg_cli.optimiser.planner import missed_keyframes
    from wyfiwyg_cli.preview.plots import MISSED_COLOUR, RC, new_figure
    from wyfiwyg_cli.preview.series import compass_text

    frames = render_keyframes(result, width)
    shot, traj = result.shot, result.trajectory
    errs = keyframe_errors(traj, shot, traj.keyframe_times)
    missed = {m.index for m in missed_keyframes(result)}  # beyond the tolerance the plan was made with
    pairs = 1 if len(frames) <= 3 else 2
    rows = math.ceil(len(frames) / pairs)
    h, w = frames[0][0].shape[:2]
    size = (pairs * 2 * (w + 12) / dpi, rows * (h + TITLE_PX + 8) / dpi + 0.45)
    with matplotlib.rc_context({**RC, "axes.grid": False}):
        fig = new_figure(size, dpi)
        axes = fig.subplots(rows, 2 * pairs, squeeze=False)
        for ax in axes.ravel():
            ax.set_axis_off()
        above = profile.side_view(result).keyframe_above_ground if shot.terrain is not None else [None] * len(frames)
        for i, ((asked, delivered), k, agl) in enumerate(zip(frames, shot.keyframes, above, strict=True)):
            row, col = divmod(i, pairs)
            a_ax, d_ax = axes[row, 2 * col], axes[row, 2 * col + 1]
            for ax, image in ((a_ax, asked), (d_ax, delivered)):
                ax.imshow(image, interpolation="none")
                # The optical axis, to compare framing where no look_at target is marked.
                ax.plot([w / 2 - 0.5], [h / 2 - 0.5], marker="+", markersize=14, color="white", mew=1.2)
            a_ax.set_title(f"{k.name} asked: heading {compass_text(math.degrees(k.heading_rad))}°, "
                           f"pitch {math.degrees(k.pitch_rad):.0f}°\nat {_xyz(k.position)}"
                           + (f", {agl:.0f} m above ground" if agl is not None else ""), fontsize=8)
            d_ax.set_title(f"delivered at t = {traj.keyframe_times[i]:.2f} s\n"
                           f"{'missed by' if i in missed else 'off by'} {errs['position_m'][i]:.2f} m, "
                           f"heading {math.degrees(errs['heading_rad'][i]):.1f}°, "
                           f"pitch {math.degrees(errs['pitch_rad'][i]):.1f}°", fontsize=8,
                           **({"color": MISSED_COLOUR} if i in missed else {}))
        fig.suptitle(f"{shot.name}: keyframes asked (left) and delivered (right)", fontsize=10)
    return fig


def _xyz(p) -> str:
    return f"E {p[0]:.0f}, N {p[1]:.0f}, U {p[2]:.0f} m"
