"""The camera's view for the page, as PNG: at any time of a plan (the slider) and at each keyframe,
asked and delivered. The renderer is the preview's own (Pillow polygons, ~10 ms at 640x360 here),
made once per plan."""

from __future__ import annotations

import io
import threading

import numpy as np

from wyfiwyg_cli.preview.camera import SceneRenderer, View

FRAME_WIDTH = 640  # px, the slider's view
KEYFRAME_WIDTH = 320  # px, each keyframe's asked and delivered views


class PlanFrames:
    """Frames of one plan, its renderers made once (the scene's boxes, the ground grid)."""

    def __init__(self, result):
        self.result = result
        self._lock = threading.Lock()  # the server's threads share the renderers and the keyframes' PNGs
        self._renderers: dict[int, SceneRenderer] = {}
        self._keyframes: dict[tuple[int, bool], bytes] = {}

    def _renderer(self, width: int) -> SceneRenderer:
        with self._lock:
            if width not in self._renderers:
                self._renderers[width] = SceneRenderer.for_plan(self.result, width)
            return self._renderers[width]

    def at_time(self, t: float) -> bytes:
        """PNG of the camera's view at time `t` of the plan (clamped to the shot)."""
        traj = self.result.trajectory
        pose = traj.at_time(float(np.clip(t, 0.0, traj.duration)))
        view = View(pose.position, float(pose.heading_rad), float(pose.pitch_rad))
        return png(self._renderer(FRAME_WIDTH).render(view))

    def keyframe(self, index: int, delivered: bool) -> bytes:
        """PNG of keyframe `index` as asked, or as the plan delivers it (a look_at target marked); made
        once per plan."""
        from wyfiwyg_cli.preview.contact import keyframe_views

        key = (index, delivered)
        if key not in self._keyframes:
            asked, got, markers = keyframe_views(self.result)[index]
            image = png(self._renderer(KEYFRAME_WIDTH).render(got if delivered else asked, markers))
            with self._lock:
                self._keyframes[key] = image
        return self._keyframes[key]


def png(image: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    # The fastest zlib level: a frame is sent once over loopback, size matters less than time.
    Image.fromarray(image).save(buf, format="PNG", compress_level=1)
    return buf.getvalue()
