"""SB3 callbacks for training on TrackedSoftSoil-v0.

- :class:`SafetyLogCallback`: episode cost and failure reasons as TensorBoard
  scalars, grouped in a Custom Scalars layout.
- :class:`StopOnSignalCallback`: ends ``learn()`` cleanly after Ctrl-C, at a rollout
  boundary.
- :class:`RolloutCheckpointCallback`: periodic (and Ctrl-C) checkpoints at rollout
  boundaries that ``tracked-env train --resume`` continues bit for bit.
- :class:`SaveVecNormalizeCallback`: stores the VecNormalize statistics next to
  EvalCallback's best model.
- :class:`RolloutThreadsCallback`: one torch thread while collecting rollouts, the config's
  ``torch_threads`` for the updates.
"""

from __future__ import annotations

import functools
import os
import pickle
import random
import re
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

    STATE = ("_cost", "_steps", "_episodes")
    """The attributes a checkpoint stores (:class:`RolloutCheckpointCallback`)."""

    def __init__(self, window: int = 100):
        super().__init__()
        self.window = window
        self._cost = None  # set at training start, or restored from a checkpoint

    def _on_training_start(self) -> None:
        if self._cost is None:
            n = self.training_env.num_envs
            self._cost = np.zeros(n)
            self._steps = np.zeros(n, dtype=int)
            self._episodes: deque = deque(maxlen=self.window)  # (cost, steps, success, failure)
        layout = {
            "safety": {
                "failure rate by reason": ["Multiline", [f"failures/{r}" for r in FAILURE_REASONS]],
                "episode cost": ["Multiline", ["safety/episode_cost"]],
                "success rate": ["Multiline", ["safety/success_rate", "eval/success_rate"]],
            }
        }
        for fmt in self.logger.output_formats:
            if isinstance(fmt, TensorBoardOutputFormat):
                fmt.writer.add_custom_scalars(layout)

    def _on_step(self) -> bool:
        for k, (info, done) in enumerate(zip(self.locals["infos"], self.locals["dones"])):
            self._cost[k] += float(info.get("cost", 0.0))
            self._steps[k] += 1
            if done:
                self._episodes.append(
                    (self._cost[k], self._steps[k], bool(info.get("is_success", False)), info.get("failure"))
                )
                self._cost[k] = 0.0
                self._steps[k] = 0
        return True

    def drop_running_episodes(self) -> None:
        """Forget the episodes under way (their envs were replaced: a curriculum's next stage)."""
        if self._cost is not None:
            self._cost[:] = 0.0
            self._steps[:] = 0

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
    """Turn the first Ctrl-C (SIGINT) into a clean stop of ``learn()`` at a rollout boundary.

    While training, SIGINT only sets :attr:`interrupted`. At the next rollout start (after
    the policy update of the rollout under way) :attr:`stopping` is set; the callbacks
    after this one see it there (:class:`RolloutCheckpointCallback` then writes the
    resumable interrupted checkpoint), and the first env step of that rollout returns
    False, so SB3 leaves ``learn()`` normally (that one step is discarded). A second Ctrl-C
    raises KeyboardInterrupt as usual. The previous handler is restored when training
    ends. (The env worker processes ignore SIGINT, see
    :func:`tracked_env.agents.envs.make_env`, so they survive to be closed properly.)
    """

    def __init__(self):
        super().__init__()
        self.interrupted = False
        self.stopping = False
        self._previous = None

    def _handler(self, signum, frame) -> None:
        if self.interrupted:
            raise KeyboardInterrupt
        self.interrupted = True
        print(
            "\nCtrl-C: stopping at the end of this rollout and saving a checkpoint "
            "(press Ctrl-C again to abort without one)",
            flush=True,
        )

    def _on_training_start(self) -> None:
        self._previous = signal.signal(signal.SIGINT, self._handler)

    def _on_training_end(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None

    def _on_rollout_start(self) -> None:
        self.stopping = self.interrupted

    def _on_step(self) -> bool:
        return not self.stopping


CHECKPOINT_PREFIX = "ppo"
CHECKPOINT_NAME = re.compile(rf"{CHECKPOINT_PREFIX}_state_(interrupted_)?(\d+)_steps\.pkl")
EVAL_CALLBACK_STATE = (
    "best_mean_reward",
    "last_mean_reward",
    "evaluations_results",
    "evaluations_timesteps",
    "evaluations_length",
    "evaluations_successes",
    "_is_success_buffer",
)
"""The attributes of SB3's EvalCallback a checkpoint stores."""


def checkpoint_files(folder, steps: int, interrupted: bool = False) -> dict[str, Path]:
    """The files of the checkpoint at ``steps`` [steps] in ``folder``: ``model``
    (``ppo_<steps>_steps.zip``, SB3's ``model.save``), ``vecnormalize``
    (``ppo_vecnormalize_<steps>_steps.pkl``, ``VecNormalize.save``) and ``state``
    (``ppo_state_<steps>_steps.pkl``, the rest; written last, so its presence marks a
    complete checkpoint); ``interrupted`` puts ``interrupted_`` before the steps."""
    folder, tag = Path(folder), f"interrupted_{steps}" if interrupted else str(steps)
    return {
        "model": folder / f"{CHECKPOINT_PREFIX}_{tag}_steps.zip",
        "vecnormalize": folder / f"{CHECKPOINT_PREFIX}_vecnormalize_{tag}_steps.pkl",
        "state": folder / f"{CHECKPOINT_PREFIX}_state_{tag}_steps.pkl",
    }


def latest_checkpoint(folder) -> tuple[int, dict[str, Path]] | None:
    """``(steps, checkpoint_files)`` of the complete checkpoint with the most steps in
    ``folder`` (periodic or interrupted), or None if there is none."""
    found = []
    for path in Path(folder).glob(f"{CHECKPOINT_PREFIX}_state_*_steps.pkl"):
        m = CHECKPOINT_NAME.fullmatch(path.name)
        if m:
            found.append((int(m.group(2)), bool(m.group(1))))
    if not found:
        return None
    steps, interrupted = max(found)
    return steps, checkpoint_files(folder, steps, interrupted)


class RolloutCheckpointCallback(BaseCallback):
    """Resumable checkpoints, at rollout boundaries only.

    SB3's CheckpointCallback saves from ``_on_step``, in the middle of a rollout: the
    rollout collected so far, the step just taken (not yet in ``_last_obs``) and the
    policy update that follows are not in such a checkpoint, so training cannot continue
    from it as it would have. This callback saves at the start of a rollout (after the
    previous policy update, before any env step) and at the end of training, when the
    state is complete: every ``save_freq`` [steps], that is at the first boundary at or
    after each multiple of ``save_freq`` (boundaries are ``n_steps * n_envs`` steps apart),
    and at the boundary where :class:`StopOnSignalCallback` stops after a Ctrl-C (the
    ``interrupted_`` checkpoint).

    A checkpoint (:func:`checkpoint_files`) is the model (``model.save``: policy, optimizer,
    ``_last_obs``, ``_last_original_obs``, ``_last_episode_starts``, the episode info
    buffers, ``num_timesteps``, ``_n_updates``, PPO-Lagrangian's multiplier and running
    episode costs), the VecNormalize statistics (``VecNormalize.save``), and a state
    pickle: the training VecEnv under VecNormalize (:func:`snapshot_vec_env`: the native
    vector env's arrays and per-env Generators, DummyVecEnv's or SubprocVecEnv's envs with
    their wrappers), VecNormalize's running discounted returns (which
    ``VecNormalize.save`` leaves out), the evaluation env, the torch, numpy and ``random``
    global RNG states, the callbacks' call count, the state of ``stateful`` callbacks
    (SB3's EvalCallback: :data:`EVAL_CALLBACK_STATE`; others: their ``STATE`` attributes)
    and :attr:`stage`, the curriculum stage the training envs are of
    (:func:`tracked_env.agents.train.enter_stage` sets it; 0 without a curriculum).
    """

    def __init__(
        self,
        save_freq: int,
        save_path,
        stop: StopOnSignalCallback,
        eval_env=None,
        stateful: tuple = (),
        verbose: int = 0,
    ):
        super().__init__(verbose)
        self.save_freq = save_freq
        self.save_path = Path(save_path)
        self.stop = stop
        self.eval_env = eval_env
        self.stateful = tuple(stateful)
        self.last_saved = 0  # [steps] the boundary of the last checkpoint (or of the start)
        self.interrupted_at: int | None = None
        self.stage = 0
        self._in_rollout = False

    def _on_training_start(self) -> None:
        self.last_saved = self.num_timesteps

    def _on_rollout_start(self) -> None:
        self._in_rollout = True
        if self.num_timesteps // self.save_freq > self.last_saved // self.save_freq:
            self.save()
        if self.stop.stopping:
            self.save(interrupted=True)
            self.interrupted_at = self.num_timesteps

    def _on_rollout_end(self) -> None:
        self._in_rollout = False

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        # the loop ran out (not stopped mid-rollout): the state after the last update
        if not self._in_rollout and self.num_timesteps // self.save_freq > self.last_saved // self.save_freq:
            self.save()

    def save(self, interrupted: bool = False) -> dict[str, Path]:
        """Write the checkpoint of the current boundary; return its files."""
        import torch as th
        from stable_baselines3.common.vec_env import VecNormalize

        steps = self.num_timesteps
        files = checkpoint_files(self.save_path, steps, interrupted)
        self.save_path.mkdir(parents=True, exist_ok=True)
        self.model.save(files["model"])
        vec_normalize = self.model.get_vec_normalize_env()
        vec_normalize.save(str(files["vecnormalize"]))
        eval_inner = self.eval_env.venv if isinstance(self.eval_env, VecNormalize) else self.eval_env
        states = {}
        for callback in self.stateful:
            keys = getattr(callback, "STATE", EVAL_CALLBACK_STATE)
            states[type(callback).__name__] = {k: getattr(callback, k) for k in keys}
        state = {
            "timesteps": steps,
            "vec_env": snapshot_vec_env(vec_normalize.venv),
            "vec_normalize_returns": vec_normalize.returns,
            "eval_vec_env": eval_inner,
            "rng": {"torch": th.get_rng_state(), "numpy": np.random.get_state(), "random": random.getstate()},
            "n_calls": self.n_calls,
            "callbacks": states,
            "stage": self.stage,
        }
        partial = files["state"].with_suffix(".partial")
        with open(partial, "wb") as fh:
            pickle.dump(state, fh)
        os.replace(partial, files["state"])
        self.last_saved = steps
        if self.verbose >= 1:
            print(f"Saving checkpoint to {files['model']}")
        return files


def snapshot_vec_env(venv):
    """A picklable snapshot of ``venv`` for :func:`restore_vec_env`: the VecEnv itself, or,
    for a SubprocVecEnv (whose envs live in its worker processes), each worker env's class
    and instance dict, fetched with SB3's ``get_attr("__class__")`` and
    ``env_method("__getstate__")`` (the worker pickles its whole env, wrappers included,
    into the pipe)."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    if isinstance(venv, SubprocVecEnv):
        return ("subproc", list(zip(venv.get_attr("__class__"), venv.env_method("__getstate__"))))
    return ("pickled", venv)


def restore_vec_env(snapshot):
    """The VecEnv of a :func:`snapshot_vec_env` snapshot, in the state it was taken in (a
    SubprocVecEnv gets new workers holding the snapshot's envs)."""
    kind, data = snapshot
    if kind == "pickled":
        return data
    from stable_baselines3.common.vec_env import SubprocVecEnv

    return SubprocVecEnv([functools.partial(_rebuilt_env, cls, state) for cls, state in data])


def _rebuilt_env(cls, state: dict):
    """A worker's env from its class and instance dict; the worker ignores SIGINT, as
    :func:`tracked_env.agents.envs.make_env`'s do."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    env = cls.__new__(cls)
    env.__dict__.update(state)
    return env


def restore_checkpoint_state(state: dict, callbacks: list) -> None:
    """Put a checkpoint's RNG states and callback states back (after ``PPO.load``, which
    reseeds the global RNGs): every callback's call count, and the ``state["callbacks"]``
    attributes of the callbacks of those class names."""
    import torch as th

    th.set_rng_state(state["rng"]["torch"])
    np.random.set_state(state["rng"]["numpy"])
    random.setstate(state["rng"]["random"])
    for callback in callbacks:
        callback.n_calls = state["n_calls"]
        for key, value in state["callbacks"].get(type(callback).__name__, {}).items():
            setattr(callback, key, value)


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


class RolloutThreadsCallback(BaseCallback):
    """Torch's intra-op threads: 1 while a rollout is collected, ``threads`` for the updates.

    During a rollout the envs step on the cores (the native vector env's numba threads) and
    the policy's forward pass over ``n_envs`` observations is too small to gain from more
    threads, whose waiting for work takes cycles from the envs'; the updates' minibatch
    products gain from all of them. On TrackedTerrainHard-v1 with configs/ppo_terrain_v1.yaml
    (2 threads) the rollouts took 20 % more wall time with torch on 2 threads.
    """

    def __init__(self, threads: int):
        super().__init__()
        self.threads = int(threads)

    def _on_rollout_start(self) -> None:
        import torch as th

        th.set_num_threads(1)

    def _on_rollout_end(self) -> None:
        import torch as th

        th.set_num_threads(self.threads)

    def _on_step(self) -> bool:
        return True
