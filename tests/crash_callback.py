"""A callback that crashes training at a given env step (shared by the checkpoint and train tests)."""

from __future__ import annotations

from stable_baselines3.common.callbacks import BaseCallback


class Crash(BaseCallback):
    """Raise inside learn once the model has ``at`` env steps (a crash between checkpoints)."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.model.num_timesteps >= self.at:
            raise RuntimeError("simulated crash")
        return True
