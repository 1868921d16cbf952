"""Episode videos: frame times in real time at any control rate, MP4 and GIF files of the right length and size,
several policies side by side on the same episode, and ``constrained-evaluate --video``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import constrained_envs  # noqa: F401
from constrained_envs.sim.video import Player, check_video_path, frame_steps, record_episodes, write_video

imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")


def test_frames_show_the_state_at_their_own_time():
    assert frame_steps(600, 100, 25) == list(range(0, 601, 4))  # 6 s: 151 frames, every 4th env step
    steps = frame_steps(100, 100, 30)  # 1 s at 30 fps: the env step nearest to i / 30 s
    assert len(steps) == 31 and steps[:4] == [0, 3, 7, 10] and steps[-1] == 100
    assert frame_steps(50, 50, 50) == list(range(51))
    with pytest.raises(ValueError, match="fps"):
        frame_steps(10, 100, 0)
    with pytest.raises(ValueError, match=r"\.mp4"):
        check_video_path("clip.avi")


def _frames(n, height=31, width=45):
    return [np.full((height, width, 3), (5 * i) % 256, np.uint8) for i in range(n)]


def test_an_mp4_plays_in_real_time_at_any_size(tmp_path):
    path = write_video(_frames(50), tmp_path / "sub" / "clip.mp4", fps=25)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == 50 and seconds == pytest.approx(2.0, abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(path))
    assert next(reader)["size"] == (46, 32)  # odd sizes padded by one pixel (4:2:0 needs even sizes)
    assert not list(tmp_path.glob("sub/.*"))  # no partial file left


def test_a_gif_stores_the_frame_time_and_loops(tmp_path):
    from PIL import Image

    path = write_video(_frames(6, 20, 24), tmp_path / "clip.gif", fps=12.5)
    with Image.open(path) as gif:
        assert gif.n_frames == 6 and gif.size == (24, 20)
        assert gif.info["duration"] == 80 and gif.info["loop"] == 0


def test_policies_side_by_side_run_the_same_episode_and_an_early_end_holds_its_frame(tmp_path):
    def player(prior, **kwargs):
        env = gym.make("constrained_envs/WallPolish-v0", prior=prior, residual_scale=0.0, duration=0.4,
                       disable_env_checker=True, **kwargs)
        return Player(env, lambda _obs: np.zeros(2), prior)

    players = [player("parra_vega_force"), player("pd", force_limit=1.0)]  # pd: ends at once on the low limit
    report = record_episodes(players, tmp_path / "both.mp4", seed=0, fps=25, width=96, height=64)
    assert report.frames == 11 and report.fps == 25.0
    assert report.endings == ("time_limit", "force_limit") and report.steps[0] == 40 and report.steps[1] < 40
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(report.path))
    assert frames == 11
    reader = imageio_ffmpeg.read_frames(str(report.path))
    assert next(reader)["size"] == (192, 64)
    for p in players:
        p.env.close()


def test_constrained_evaluate_writes_videos_of_its_episodes(tmp_path, monkeypatch):
    from agents.cli.evaluate import main

    monkeypatch.chdir(tmp_path)
    args = ["--policies", "pd", "slotine_li", "parra_vega_force", "--tasks", "PayloadTracking", "--no-plots",
            "--no-progress", "--video", "--video-size", "80x64", "--video-fps", "10"]
    assert main([*args, "--side-by-side"]) == 0
    (video,) = (tmp_path / "runs" / "eval" / "videos").iterdir()  # parra_vega_force cannot serve the task
    assert video.name == "PayloadTracking_nominal_seed0_ep0_side_by_side.mp4"
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == 21 and next(imageio_ffmpeg.read_frames(str(video)))["size"] == (160, 64)
    assert main([*args, "--video-format", "gif"]) == 0
    assert sorted(p.name for p in (tmp_path / "runs" / "eval" / "videos").glob("*.gif")) == [
        "PayloadTracking_nominal_seed0_ep0_pd.gif", "PayloadTracking_nominal_seed0_ep0_slotine_li.gif"]
