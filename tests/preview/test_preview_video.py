"""Video: frame count and size, MP4 through the bundled ffmpeg, GIF fallback."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from tests.preview.test_preview_fixtures import make_result
from wyfiwyg_cli.preview import video
from wyfiwyg_cli.preview.camera import SceneRenderer, View

FPS = 4.0
WIDTH = 96


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return make_result(tmp_path_factory.mktemp("shot"))


def test_frames_cover_the_shot_at_the_frame_rate(result):
    frames = list(video.frames(result, FPS, WIDTH))
    # 14 s at 4 fps, both ends included.
    assert len(frames) == video.frame_count(result.trajectory, FPS) == 57
    assert all(f.shape == (64, WIDTH, 3) for f in frames)  # camera aspect 1.5
    assert not np.array_equal(frames[0], frames[-1])  # the camera moved
    # The last frame is the view at the shot's end.
    end = result.trajectory.at_time(result.trajectory.duration)
    renderer = SceneRenderer.for_shot(result.shot, WIDTH, extent=60.0)
    last = renderer.render(View(end.position, float(end.heading_rad), float(end.pitch_rad)))
    # Below the time caption, the frame is exactly that view.
    assert np.array_equal(frames[-1][32:], last[32:])
    assert not np.array_equal(frames[-1][:32], last[:32])


def test_mp4_has_every_frame_at_the_stated_size(result, tmp_path):
    import imageio_ffmpeg

    from wyfiwyg_cli.base.progress import listening

    calls = []
    with listening(lambda task, done, total: calls.append((task, done, total))):
        made = video.write_video(result, tmp_path / "shot", FPS, WIDTH, "mp4")
    assert made.path == tmp_path / "shot.mp4" and made.warning is None
    task = f"rendering {result.shot.name}"
    assert calls == [(task, i + 1, made.frames) for i in range(made.frames)] + [(task, None, None)]
    reader = imageio_ffmpeg.read_frames(str(made.path))
    meta = reader.__next__()
    assert tuple(meta["size"]) == (WIDTH, 64) and meta["fps"] == pytest.approx(FPS)
    decoded = list(reader)
    assert len(decoded) == made.frames == 57
    # Lossy, but the first frame must look like the render.
    first = np.frombuffer(decoded[0], np.uint8).reshape(64, WIDTH, 3).astype(int)
    assert np.abs(first - next(video.frames(result, FPS, WIDTH)).astype(int)).mean() < 8


def test_gif_where_no_encoder_works(result, tmp_path, monkeypatch):
    import imageio_ffmpeg

    def missing():
        raise RuntimeError("No ffmpeg exe could be found.")

    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", missing)
    made = video.write_video(result, tmp_path / "shot", FPS, WIDTH, "mp4")
    assert made.path == tmp_path / "shot.gif" and "No ffmpeg" in made.warning
    assert not (tmp_path / "shot.mp4").exists()
    with Image.open(made.path) as gif:
        assert gif.size == (WIDTH, 64) and gif.n_frames == 57
        assert gif.info["duration"] == 250
