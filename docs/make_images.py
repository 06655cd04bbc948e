"""Regenerate the README's pictures: `python docs/make_images.py` from the repository root.

docs/images/reveal.sheet.png is the shot sheet of shots/reveal.yaml and docs/images/reveal.contact.png
its keyframe contact sheet, as `wyfiwyg preview shots/reveal.yaml --out-dir docs/images --dpi 80` draws them.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from wyfiwyg_cli.planner import plan_shot  # noqa: E402
from wyfiwyg_cli.preview import contact, plots  # noqa: E402
from wyfiwyg_cli.shot import load_shot  # noqa: E402

IMAGES = ROOT / "docs" / "images"
DPI = 80


def main() -> None:
    result = plan_shot(load_shot(ROOT / "shots" / "reveal.yaml"))
    written = [
        plots.save_figure(plots.shot_sheet([result], dpi=DPI), IMAGES / "reveal.sheet.png", "png"),
        plots.save_figure(contact.contact_sheet(result, dpi=DPI), IMAGES / "reveal.contact.png", "png"),
    ]
    for path in written:
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
