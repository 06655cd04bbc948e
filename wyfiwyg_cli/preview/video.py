"""The whole shot as the camera sees it: MP4 through imageio-ffmpeg's bundled ffmpeg, or an animated
GIF (Pillow) where no encoder works. MP4 frames are streamed to the encoder one at a time; a GIF
keeps its palette frames in memory, as Pillow writes it in one call."""

from __future__ import annotations

import contextlib
import io
import os
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from wyfiwyg_cli.base import progress
from wyfiwyg_cli.base.errors import OutputError
from wyfiwyg_cli.base.fileio import output_path, write_atomic
from wyfiwyg_cli.preview.camera import SceneRenderer, View, font

VIDEO_WIDTH = 640
FORMATS = ("mp4", "gif")


@dataclass(frozen=True)
class VideoResult:
    path: Path
    frames: int
    fps: float
    warning: str | None = None  # why the requested format was not used


def frame_count(traj, fps: float) -> int:
    return len(traj.sample(fps).t)


def cost(result, fps: float, width: int, fmt: str):
    """The budget's estimate of rendering `result` (before any frame is)."""
    from wyfiwyg_cli.optimiser.budget import render_estimate

    count = int(result.trajectory.duration * fps) + 1
    return render_estimate(result.shot.name, count, width, round(width / result.shot.camera.aspect), fmt == "gif")


def frames(result, fps: float, width: int = VIDEO_WIDTH) -> Iterator[np.ndarray]:
    """(H, W, 3) uint8 frames at `fps`, both ends of the shot included, captioned with the time."""
    from PIL import Image, ImageDraw

    traj = result.trajectory
    pose = traj.sample(fps)
    renderer = SceneRenderer.for_plan(result, width, supersample=1 if width >= 960 else 2)
    size = max(8, width // 40)
    for t, p, h, pitch in zip(pose.t, pose.position, pose.heading_rad, pose.pitch_rad, strict=True):
        img = Image.fromarray(renderer.render(View(p, float(h), float(pitch))))
        caption = f"{result.shot.name}  t = {t:5.2f} s"
        ImageDraw.Draw(img).text((size // 2, size // 2), caption, fill=(20, 20, 20), font=font(size))
        yield np.asarray(img)


def write_video(result, stem: Path, fps: float = 15.0, width: int = VIDEO_WIDTH, fmt: str = "mp4") -> VideoResult:
    """Render and encode to `stem`.mp4 (or .gif); falls back to GIF, with a warning, when the
    bundled ffmpeg is missing or fails. Each frame is reported (base/progress.py)."""
    count = frame_count(result.trajectory, fps)
    task = f"rendering {result.shot.name}"
    with progress.span(task):
        return _write(result, stem, fps, width, fmt, count, task)


def _write(result, stem: Path, fps: float, width: int, fmt: str, count: int, task: str) -> VideoResult:
    if fmt == "mp4":
        try:
            data = _encode_mp4(_counted(frames(result, fps, width), task, count), fps)
            return VideoResult(write_atomic(output_path(stem.parent, stem.name, ".mp4"), data), count, fps)
        except _EncoderMissing as exc:
            warning = f"no MP4 encoder ({exc}); wrote a GIF instead"
    else:
        warning = None
    data = _encode_gif(_counted(frames(result, fps, width), task, count), fps)
    return VideoResult(write_atomic(output_path(stem.parent, stem.name, ".gif"), data), count, fps, warning)


class _EncoderMissing(Exception):
    pass


def _counted(it: Iterator[np.ndarray], task: str, count: int) -> Iterator[np.ndarray]:
    for i, frame in enumerate(it):
        yield frame
        progress.report(task, i + 1, count)


def _encode_mp4(frame_iter: Iterator[np.ndarray], fps: float) -> bytes:
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        raise _EncoderMissing(str(exc).splitlines()[0]) from exc
    first = next(frame_iter)
    h, w = first.shape[:2]
    with tempfile.TemporaryDirectory(prefix="wyfiwyg-video-") as tmp:
        path = os.path.join(tmp, "video.mp4")
        # Even sizes are all yuv420p needs; the default 16-pixel blocks would rescale 640x360.
        writer = imageio_ffmpeg.write_frames(
            path, (w, h), fps=fps, codec="libx264", pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
            macro_block_size=2, ffmpeg_log_level="error", output_params=["-preset", "veryfast", "-crf", "23"],
        )
        try:
            writer.send(None)
            writer.send(np.ascontiguousarray(first))
            for frame in frame_iter:
                writer.send(np.ascontiguousarray(frame))
            writer.close()
        except (OSError, RuntimeError) as exc:
            raise _EncoderMissing(f"ffmpeg failed: {exc}") from exc
        except BaseException as exc:
            # An interrupt: told of it, imageio-ffmpeg kills ffmpeg (closing would wait for it to encode
            # every frame sent), which must not write on into the temporary folder as it is removed.
            with contextlib.suppress(BaseException):
                writer.throw(exc)
            raise
        try:
            with open(path, "rb") as fh:
                return fh.read()
        except OSError as exc:
            raise OutputError(f"{path}: cannot read the encoded video: {exc.strerror}") from exc


def _encode_gif(frame_iter: Iterator[np.ndarray], fps: float) -> bytes:
    from PIL import Image

    images = [Image.fromarray(f).quantize(128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
              for f in frame_iter]
    buf = io.BytesIO()
    # GIF delays are in 10 ms steps: 15 fps plays at 1/0.07 = 14.3 fps.
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps),
                   loop=0, optimize=False)
    return buf.getvalue()
