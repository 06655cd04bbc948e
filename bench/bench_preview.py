"""Preview benchmarks against the issue's budgets: the shot sheet of a 60 s shot (< 5 s) and a 20 s
video at 15 fps (< 60 s), plus the contact sheet, one camera frame, and frames and a video over
hillside's terrain model against the flat ground. The shots are planned once
(not timed); medians of several repeats. Run from the repository root: `python bench/bench_preview.py`.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from _common import median_s, print_rows  # noqa: E402

from wyfiwyg_cli.optimiser.planner import plan_shot  # noqa: E402
from wyfiwyg_cli.preview import contact, plots, video  # noqa: E402
from wyfiwyg_cli.preview.camera import SceneRenderer, View  # noqa: E402
from wyfiwyg_cli.shotfile.load import load_shot  # noqa: E402

SHEET_BUDGET_S = 5.0
VIDEO_BUDGET_S = 60.0


def _shot_text(duration: float) -> str:
    """A city pass of `duration` seconds: six keyframes, three boxes, a point, the ground."""
    times = [round(duration * f, 2) for f in (0, 0.2, 0.4, 0.6, 0.8, 1.0)]
    return f"""\
version: 1
name: bench {duration:g} s
limits: {{max_altitude: 100, max_distance: 200}}
keyframes:
  - {{position: [0, -80, 5], heading: 0, pitch: 0, time: {times[0]}}}
  - {{position: [-30, -40, 20], look_at: [0, 20, 20], time: {times[1]}}}
  - {{position: [-50, 10, 35], heading: 60, pitch: -15, time: {times[2]}}}
  - {{position: [-10, 60, 45], look_at: [0, 20, 20], time: {times[3]}}}
  - {{position: [40, 50, 40], heading: 220, pitch: -25, time: {times[4]}}}
  - {{position: [60, -20, 30], look_at: [0, 20, 0], time: {times[5]}}}
scene:
  - {{name: hall, box: {{center: [0, 20, 20], size: [30, 20, 40]}}}}
  - {{name: tower, box: {{center: [30, 10, 30], size: [10, 10, 60]}}}}
  - {{name: shed, box: {{center: [-30, 40, 5], size: [15, 10, 10]}}}}
  - {{name: mast, point: [0, -40, 15]}}
  - {{ground: {{size: 300}}}}
"""


def _plan(tmp: Path, duration: float):
    path = tmp / f"bench{duration:g}.yaml"
    path.write_text(_shot_text(duration))
    return plan_shot(load_shot(path))



def run() -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    with tempfile.TemporaryDirectory(prefix="wyfiwyg-bench-preview-") as tmp_name:
        tmp = Path(tmp_name)
        long, short = _plan(tmp, 60.0), _plan(tmp, 20.0)

        plots.save_figure(plots.shot_sheet([long]), tmp / "warm.png", "png")  # imports, font cache
        sheet = median_s(lambda: plots.save_figure(plots.shot_sheet([long]), tmp / "s.png", "png"), 3)
        rows.append(("shot sheet, 60 s shot, PNG 1800x1250 (median of 3)",
                     f"{sheet:.2f} s = {sheet / SHEET_BUDGET_S:.0%} of the 5 s budget"))
        both = [long, short]
        overlay = median_s(lambda: plots.save_figure(plots.shot_sheet(both), tmp / "o.png", "png"), 3)
        rows.append(("shot sheet, 60 s + 20 s overlaid (median of 3)", f"{overlay:.2f} s"))
        cs = median_s(lambda: plots.save_figure(contact.contact_sheet(long), tmp / "c.png", "png"), 3)
        rows.append(("contact sheet, 6 keyframes x 2 frames of 480 px (median of 3)", f"{cs:.2f} s"))

        renderer = SceneRenderer.for_shot(long.shot, video.VIDEO_WIDTH)
        pose = long.trajectory.at_time(long.trajectory.duration / 2)
        view = View(pose.position, float(pose.heading_rad), float(pose.pitch_rad))
        frame = median_s(lambda: renderer.render(view), 50)
        rows.append(("one camera frame, 640x360, 2x supersampled (median of 50)", f"{frame * 1e3:.1f} ms"))

        frames = video.frame_count(short.trajectory, 15.0)
        mp4 = median_s(lambda: video.write_video(short, tmp / "v", 15.0, fmt="mp4"), 3)
        rows.append((f"video, 20 s at 15 fps = {frames} frames, MP4 640x360 (median of 3)",
                     f"{mp4:.2f} s = {mp4 / VIDEO_BUDGET_S:.0%} of the 60 s budget, "
                     f"{mp4 / frames * 1e3:.1f} ms a frame"))
        gif = median_s(lambda: video.write_video(short, tmp / "v", 15.0, fmt="gif"), 1)
        rows.append(("video, the same as GIF (Pillow, one run)",
                     f"{gif:.2f} s = {gif / mp4:.1f}x the MP4 time"))

        hill = plan_shot(load_shot(ROOT / "shots" / "hillside.yaml"))
        over = SceneRenderer.for_plan(hill, video.VIDEO_WIDTH)
        flat = SceneRenderer.for_plan(hill, video.VIDEO_WIDTH)
        flat.meshes = ()  # the same views over the flat ground, for the ratio
        views = [View(p, float(h), float(q)) for p, h, q in zip(*_poses(hill, 40), strict=True)]
        on_ground = median_s(lambda: [over.render(v) for v in views], 3) / len(views)
        on_flat = median_s(lambda: [flat.render(v) for v in views], 3) / len(views)
        rows.append(("hillside frame over its terrain model, 640x360 (40 views along the shot, median of 3)",
                     f"{on_ground * 1e3:.1f} ms = {on_ground / on_flat:.1f}x the flat ground's {on_flat * 1e3:.1f} ms"))
        count = video.frame_count(hill.trajectory, 3.0)
        over_video = median_s(lambda: video.write_video(hill, tmp / "h", 3.0, fmt="mp4"), 1)
        rows.append((f"hillside video over its terrain model, 100 s at 3 fps = {count} frames, MP4 (one run)",
                     f"{over_video:.2f} s = {over_video / mp4:.1f}x the flat 20 s video's {frames} frames"))
    return rows


def _poses(result, count: int):
    pose = result.trajectory.at_time([result.trajectory.duration * i / (count - 1) for i in range(count)])
    return pose.position, pose.heading_rad, pose.pitch_rad


if __name__ == "__main__":
    print_rows(run())
