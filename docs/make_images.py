"""Regenerate the README's pictures: `make images` (or `python docs/make_images.py` from the repository root).

docs/images/reveal.sheet.png is the shot sheet of shots/reveal.yaml and docs/images/reveal.contact.png
its keyframe contact sheet, as `wyfiwyg preview shots/reveal.yaml --out-dir docs/images --dpi 80` draws them;
docs/images/hillside.sheet.png and hillside.contact.png are those of shots/hillside.yaml, over its terrain
model (the relief on the map, the side view over the ground, the camera's view of the hill).
docs/images/reveal.figures.json records the figures they show (the sheet's title, the jerk peak of each
segment), so that a test can tell, without comparing pixels, when a change of the planner has made the
pictures stale.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wyfiwyg_cli.optimiser.planner import plan_shot  # noqa: E402
from wyfiwyg_cli.preview import contact, plots  # noqa: E402
from wyfiwyg_cli.shotfile.load import load_shot  # noqa: E402

IMAGES = ROOT / "docs" / "images"
SHOT = ROOT / "shots" / "reveal.yaml"
OVER_TERRAIN = ROOT / "shots" / "hillside.yaml"
FIGURES = IMAGES / "reveal.figures.json"
DPI = 80


def figures(result) -> dict:
    """What the pictures show in numbers: the sheet's title, and the peak |jerk| (m/s^3, 0.1) of each
    segment between keyframes, as the jerk panel draws it."""
    traj = result.trajectory
    jerk, t = np.linalg.norm(traj.jerk, axis=1), traj.t[1:-1]
    bounds = traj.keyframe_times
    peaks = [round(float(jerk[(t >= a) & (t <= b)].max(initial=0.0)), 1)
             for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    return {"title": plots.sheet_title(result), "jerk_peaks_mps3": peaks}


def main() -> None:
    result = plan_shot(load_shot(SHOT))
    written = []
    for shot, r in ((SHOT, result), (OVER_TERRAIN, plan_shot(load_shot(OVER_TERRAIN)))):
        stem = shot.stem
        written += [plots.save_figure(plots.shot_sheet([r], dpi=DPI), IMAGES / f"{stem}.sheet.png", "png"),
                    plots.save_figure(contact.contact_sheet(r, dpi=DPI), IMAGES / f"{stem}.contact.png", "png")]
    FIGURES.write_text(json.dumps(figures(result), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    for path in [*written, FIGURES]:
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
