"""Episode videos: record frames of one or several envs in real time and write MP4 or GIF.

:func:`record_episodes` runs envs of this package side by side on the same
episode (each env with its own action function: a prior, its residual agent
and a pure agent, say), takes a frame of each at the video's frame times
(:meth:`~constrained_envs.env.ConstrainedArmEnv.render_frame`: arm, surface,
desired path, contact point, sensed and desired force, caption) and writes
them tiled left to right: frame ``i`` shows the state at ``t = i / fps``
(the env step nearest to it), so the video plays in real time at any
``control_hz``. An env whose episode ends early holds its last frame, marked
with how it ended. The file type follows the suffix: ``.mp4`` (H.264 through
imageio-ffmpeg; an odd frame size is padded by one pixel, as 4:2:0 video
needs even sizes) or ``.gif`` (Pillow, for small looping pictures).

imageio and imageio-ffmpeg come with the ``video`` extra
(``pip install "constrained-envs[video]"``); Pillow, which draws the frames,
with the base install.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: Frames per second of a video unless told otherwise.
DEFAULT_FPS = 25
VIDEO_SUFFIXES = (".mp4", ".gif")

Action = Callable[[Any], Any]


@dataclass(frozen=True)
class Player:
    """One tile of a video: an env (made with this package's ID), the function from its observation to
    an action, and the title shown in its caption."""

    env: Any
    act: Action
    title: str


@dataclass(frozen=True)
class VideoReport:
    """What :func:`record_episodes` wrote: the file, its frames and frame rate, and how each tile's
    episode ended (``"time_limit"`` or the termination reason) after how many env steps."""

    path: Path
    frames: int
    fps: float
    endings: tuple[str, ...]
    steps: tuple[int, ...]

    @property
    def seconds(self) -> float:
        """Length of the video (s)."""
        return self.frames / self.fps


def frame_steps(max_steps: int, control_hz: float, fps: float) -> list[int]:
    """Env steps shown by the frames of an episode of ``max_steps`` steps: frame ``i`` shows
    step ``round(i · control_hz / fps)`` (time ``i / fps``), up to the episode's end."""
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a finite number > 0, got {fps}")
    duration = max_steps / control_hz
    count = int(math.floor(duration * fps + 1e-9)) + 1
    return [min(round(i * control_hz / fps), max_steps) for i in range(count)]


def check_video_path(path: str | Path) -> Path:
    """``path`` as a :class:`Path` ending in ``.mp4`` or ``.gif`` (``ValueError`` otherwise)."""
    path = Path(path)
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"video path {str(path)!r} must end in one of {list(VIDEO_SUFFIXES)}")
    return path


def record_episodes(players: Sequence[Player], path: str | Path, *, seed: int | None = None,
                    fps: float = DEFAULT_FPS, width: int = 640, height: int = 480) -> VideoReport:
    """Run one episode of every player in lockstep from ``reset(seed=seed)`` and write the video.

    ``width × height`` is the size of each tile (pixels); the envs must share
    ``control_hz`` and episode length. Returns a :class:`VideoReport`.
    """
    path = check_video_path(path)
    if not players:
        raise ValueError("record_episodes needs at least one player")
    bases = [p.env.unwrapped for p in players]
    rates = {(b.control_hz, b.max_steps) for b in bases}
    if len(rates) != 1:
        raise ValueError(f"the envs of a video must share control_hz and episode length, got {sorted(rates)}")
    control_hz, max_steps = rates.pop()
    runs = [_Run(player, seed) for player in players]
    shown = frame_steps(max_steps, control_hz, fps)
    frames = (np.concatenate([run.frame_at(step, width, height) for run in runs], axis=1) for step in shown)
    write_video(frames, path, fps)
    return VideoReport(path, len(shown), float(fps), tuple(r.ending or "running" for r in runs),
                       tuple(r.steps for r in runs))


class _Run:
    """One player's episode, advanced to the env step a frame shows (a finished one holds its last frame)."""

    def __init__(self, player: Player, seed: int | None) -> None:
        self.player = player
        self.observation = player.env.reset(seed=seed)[0]
        self.steps = 0
        self.ending: str | None = None
        self._frame: np.ndarray | None = None
        self._drawn: tuple[int, str | None] | None = None

    def frame_at(self, step: int, width: int, height: int) -> np.ndarray:
        env, act = self.player.env, self.player.act
        while self.ending is None and self.steps < step:
            self.observation, _, terminated, truncated, info = env.step(act(self.observation))
            self.steps += 1
            if terminated or truncated:
                self.ending = info.get("termination") or "time_limit"
        if self._drawn != (self.steps, self.ending):
            title = self.player.title
            if self.ending not in (None, "time_limit"):
                title += f": ended ({self.ending})"
            self._frame = env.unwrapped.render_frame(width, height, title=title)
            self._drawn = (self.steps, self.ending)
        return self._frame


def write_video(frames: Iterable[np.ndarray], path: str | Path, fps: float = DEFAULT_FPS) -> Path:
    """Write RGB frames (uint8, all of one size; any iterable, streamed into an MP4) to ``path``
    (``.mp4`` or ``.gif``) at ``fps``; the directory is created. The file appears whole or not at all
    (written beside it, then renamed). Returns the path."""
    path = check_video_path(path)
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a finite number > 0, got {fps}")
    try:
        import imageio.v2 as imageio
    except ImportError as exc:
        raise ModuleNotFoundError("writing videos needs imageio and imageio-ffmpeg: "
                                  'pip install "constrained-envs[video]"', name=exc.name) from exc
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")  # ffmpeg reads the suffix
    try:
        count = _write_frames(imageio, frames, partial, fps)
        if not count:
            raise ValueError("no frames to write")
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
    return path


def _write_frames(imageio: Any, frames: Iterable[np.ndarray], path: Path, fps: float) -> int:
    if path.suffix.lower() == ".gif":
        frames = list(frames)
        if frames:  # Pillow takes frame durations in ms (GIF stores 10 ms units); loop=0 loops forever
            imageio.mimsave(path, frames, format="GIF", duration=1000.0 / fps, loop=0)
        return len(frames)
    count = 0
    with imageio.get_writer(path, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
                            macro_block_size=1, ffmpeg_log_level="error") as writer:
        for frame in frames:
            h, w = frame.shape[:2]
            if h % 2 or w % 2:
                frame = np.pad(frame, ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
            writer.append_data(frame)
            count += 1
    return count


__all__ = ["DEFAULT_FPS", "VIDEO_SUFFIXES", "Player", "VideoReport", "check_video_path", "frame_steps",
           "record_episodes", "write_video"]
