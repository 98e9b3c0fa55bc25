"""SB3 callbacks for training on TrackedSoftSoil-v0.

- :class:`SafetyLogCallback`: episode cost and failure reasons as TensorBoard
  scalars, grouped in a Custom Scalars layout.
- :class:`StopOnSignalCallback`: ends ``learn()`` cleanly after Ctrl-C.
- :class:`SaveVecNormalizeCallback`: stores the VecNormalize statistics next to
  EvalCallback's best model.
"""

from __future__ import annotations

import signal
from collections import deque
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import TensorBoardOutputFormat

from tracked_env import REASONS as FAILURE_REASONS  # the env's info["failure"] values (docs/model.md §5)


class SafetyLogCallback(BaseCallback):
    """Log, over the last ``window`` finished training episodes:

    - ``safety/episode_cost``: mean summed ``info["cost"]`` per episode [-];
    - ``safety/cost_rate``: cost per step [1/step];
    - ``safety/success_rate``: share with ``info["is_success"]`` [-];
    - ``failures/<reason>``: share of episodes ended by each failure reason [-].

    Values are recorded at the end of each rollout, so they appear with SB3's
    regular log dump. TensorBoard gets a Custom Scalars layout putting all failure
    reasons in one chart.
    """

    def __init__(self, window: int = 100):
        super().__init__()
        self.window = window

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        self._cost = np.zeros(n)
        self._steps = np.zeros(n, dtype=int)
        self._episodes: deque = deque(maxlen=self.window)  # (cost, steps, success, failure)
        layout = {"safety": {
            "failure rate by reason": ["Multiline", [f"failures/{r}" for r in FAILURE_REASONS]],
            "episode cost": ["Multiline", ["safety/episode_cost"]],
            "success rate": ["Multiline", ["safety/success_rate", "eval/success_rate"]],
        }}
        for fmt in self.logger.output_formats:
            if isinstance(fmt, TensorBoardOutputFormat):
                fmt.writer.add_custom_scalars(layout)

    def _on_step(self) -> bool:
        for k, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"])):
            self._cost[k] += float(info.get("cost", 0.0))
            self._steps[k] += 1
            if done:
                self._episodes.append((self._cost[k], self._steps[k],
                                       bool(info.get("is_success", False)), info.get("failure")))
                self._cost[k] = 0.0
                self._steps[k] = 0
        return True

    def _on_rollout_end(self) -> None:
        if not self._episodes:
            return
        cost, steps, success, failure = zip(*self._episodes)
        self.logger.record("safety/episode_cost", float(np.mean(cost)))
        self.logger.record("safety/cost_rate", float(np.sum(cost) / np.sum(steps)))
        self.logger.record("safety/success_rate", float(np.mean(success)))
        for reason in FAILURE_REASONS:
            self.logger.record(f"failures/{reason}", float(np.mean([f == reason for f in failure])))


class StopOnSignalCallback(BaseCallback):
    """Turn the first Ctrl-C (SIGINT) into a clean stop of ``learn()``.

    While training, SIGINT only sets :attr:`interrupted`; the next env step returns
    False so SB3 leaves ``learn()`` normally and the caller saves a checkpoint. A
    second Ctrl-C raises KeyboardInterrupt as usual. The previous handler is
    restored when training ends. (The env worker processes ignore SIGINT, see
    :func:`tracked_env.agents.envs.make_env`, so they survive to be closed properly.)
    """

    def __init__(self):
        super().__init__()
        self.interrupted = False
        self._previous = None

    def _handler(self, signum, frame) -> None:
        if self.interrupted:
            raise KeyboardInterrupt
        self.interrupted = True
        print("\nCtrl-C: stopping after this step and saving a checkpoint "
              "(press Ctrl-C again to abort without saving)", flush=True)

    def _on_training_start(self) -> None:
        self._previous = signal.signal(signal.SIGINT, self._handler)

    def _on_training_end(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None

    def _on_step(self) -> bool:
        return not self.interrupted


class SaveVecNormalizeCallback(BaseCallback):
    """Save the training env's VecNormalize statistics to ``path`` (used on a new best)."""

    def __init__(self, path: Path):
        super().__init__()
        self.path = Path(path)

    def _on_step(self) -> bool:
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            vec_normalize.save(str(self.path))
        return True
