"""Expert-guided pretraining: behaviour cloning and DAgger from a reference policy, before PPO.

A config's ``pretrain:`` block (agents/config.py ``PRETRAIN_SCHEMA``; empty or absent: no
pretraining) makes :func:`tracked_env.agents.train.train` call :func:`pretrain` on the new
model after ``create_model`` and before ``learn``:

1. **Demonstrations**: ``episodes`` episodes of the training env
   (:func:`tracked_env.agents.envs.make_env`: the config's env id, env_kwargs and cost
   penalty) driven by the expert (a policy name of :mod:`tracked_env.baselines`, e.g.
   ``planner``, built per episode on the env it reads: the planner reads the env's
   privileged state), through the env layer's one episode runner
   :func:`tracked_env.envs.episodes.run_episode`. A :class:`Recorder` stands in for the
   policy: it records the observation and the expert's action at every visited state
   and returns the action to take.
2. **Behaviour cloning** (:func:`fit`): VecNormalize's ``obs_rms`` is set from all the
   observations collected and ``ret_rms`` from the episodes' running discounted returns
   of the training reward (as VecNormalize computes them), so the normalisation the policy
   sees when PPO starts is the one it was fitted under. The actor is fitted by **MSE of
   the Gaussian's mean on the expert's action**, with ``log_std`` left at the config's
   ``log_std_init``: with SB3's state-independent std the log-likelihood's optimum for the
   mean is the same, but maximising it also drives ``log_std`` down to the imitation
   error, which would leave PPO almost no exploration to fine-tune with. With
   ``action_space: lattice`` (a Discrete space of the lattice planner's moves,
   agents/wrappers.py ``LatticeMoves``) the labels are the index of the move nearest the
   expert's action at the observed speed (``LatticeMoves.to_index``; exactly the expert's
   move when it is the planner) and the actor is fitted by **cross-entropy** (minus the
   mean ``evaluate_actions`` log-probability of the label); the episodes still run on the
   continuous env, the learner's index mapped back by ``LatticeMoves.action``. The reward
   critic is fitted (same optimiser step, MSE) on the discounted returns of the
   normalised training reward (``VecNormalize.normalize_reward``: reward minus
   cost_penalty * cost, over sqrt(ret_rms.var)); with ``algo: ppo_lagrangian`` the cost
   critic too, on the discounted raw costs (``CostActorCriticPolicy.predict_cost_values``).
   Episodes truncated by the time limit or the arena's edge are not bootstrapped. One Adam
   (``learning_rate``) over every policy parameter but ``log_std``; ``epochs`` passes of
   shuffled ``batch_size`` minibatches (a numpy Generator seeded from the config's
   ``seed``; the global RNGs PPO uses are not touched). PPO then starts with its own,
   fresh optimiser state.
3. **DAgger** (Ross, Gordon & Bagnell 2011), ``dagger_rounds`` rounds of
   ``dagger_episodes`` episodes: the expert labels every visited state, but the action
   taken is the learner's (``deterministic=True``, on the observation normalised with the
   current statistics) except, with probability beta, the expert's. beta is
   ``dagger_beta`` in the first round and 0 in the later ones, so from the second round
   on each round's success rate is the learner's own. After each round the statistics are
   re-set from all data collected so far and the policy fitted again (``epochs`` more
   passes over the aggregate).

Reset seeds: :func:`demo_seeds`, distinct seeds drawn from the training range
[0, MAX_TRAIN_SEED] by a Generator seeded from the config's ``seed`` (never the
validation seeds of agents/tune.py, from 1 500 000, nor the held-out evaluation set's, from
2 000 000; the EvalCallback's ``seed + EVAL_SEED_OFFSET`` is left out). Collection runs
over ``jobs`` spawned processes (concurrent.futures), one task per episode; each process
builds its env once and a fresh expert per episode (the planner's go/no-go tables are
built on first use, about 5 s per process, then shared), so an episode's data depends
only on its seed and the learner, not on which process ran it or what ran there before.
The same config and seed give the same pretrained parameters (CPU, same torch threads).

Logs: one line per fit epoch and per round on stdout (``verbose``), TensorBoard scalars in
``<run>/tb/pretrain/`` (``pretrain/bc_loss`` [action units^2; lattice: nats], ``pretrain/value_loss``,
``pretrain/cost_value_loss``, ``pretrain/samples``, ``pretrain/success_rate`` and
``pretrain/beta`` per collection round), progress bars only on a terminal. The summary
:func:`pretrain` returns goes into the run's ``meta.json``. No checkpoint is written at the
end of pretraining (RolloutCheckpointCallback saves at rollout boundaries, and before the
first one the training envs have not been reset: the SubprocVecEnv's pending reset seeds
live in the main process, outside its snapshot); ``--resume`` continues from the first
periodic checkpoint on, and a run stopped before it is trained again with ``--overwrite``.

Why not the ``imitation`` library (the well-kept BC/DAgger implementation): its latest
release, 1.0.1, requires ``gymnasium~=0.29`` and ``stable-baselines3~=2.2.1``, and this
project runs gymnasium 1.x and SB3 2.9 (its wheel's metadata, checked with pip download).
"""

from __future__ import annotations

import signal
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracked_env.config import ConfigError


@dataclass(frozen=True)
class EpisodeData:
    """One collected episode: what the expert said at every visited state, and what the
    step gave."""

    seed: int
    obs: np.ndarray
    """(T, obs dim) float32, the raw (unnormalised) observations."""
    labels: np.ndarray
    """(T, action dim) float32, the expert's action at each observation; with a lattice,
    (T,) int64, the index of its move."""
    rewards: np.ndarray
    """(T,) the training reward of each step (the env's minus cost_penalty * cost)."""
    costs: np.ndarray
    """(T,) info["cost"] of each step [cost]."""
    outcome: str
    learner_share: float
    """Share of the steps whose action was the learner's [-]."""


class Recorder:
    """The policy :func:`run_episode` drives: record (observation, expert's action), return
    the expert's action, or (with a ``learner``, with probability 1 - ``beta``) the
    learner's. ``learner``: ``(policy, vec_normalize)``, an SB3 policy and the VecNormalize
    whose ``normalize_obs`` it sees observations through. ``lattice``: a
    :class:`tracked_env.agents.wrappers.LatticeMoves` for a learner of lattice indices: the
    label is the index of the expert's move, and the learner's index is returned as the
    env's continuous action."""

    def __init__(self, expert, learner=None, beta: float = 1.0, rng=None, lattice=None):
        self.expert, self.learner, self.beta, self.rng = expert, learner, beta, rng
        self.lattice = lattice
        self.obs, self.labels = [], []
        self.learner_steps = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, state = self.expert.predict(
            observation, state=state, episode_start=episode_start, deterministic=True
        )
        self.obs.append(np.array(observation, dtype=np.float32))
        lattice = self.lattice
        speed = None if lattice is None else lattice.speed(observation)
        self.labels.append(
            np.array(action, dtype=np.float32)
            if lattice is None
            else np.int64(lattice.to_index(action, speed))
        )
        if self.learner is not None and self.rng.random() >= self.beta:
            policy, vec_normalize = self.learner
            action, _ = policy.predict(vec_normalize.normalize_obs(observation), deterministic=True)
            if lattice is not None:
                action = lattice.action(int(action), speed)
            self.learner_steps += 1
        return action, state


def demo_seeds(seed: int, n: int) -> np.ndarray:
    """``n`` distinct reset seeds in [0, MAX_TRAIN_SEED]: the first of a permutation drawn by a
    Generator seeded from the config's ``seed`` (so fewer episodes are a prefix of more),
    without the EvalCallback's ``seed + EVAL_SEED_OFFSET``."""
    from tracked_env.agents.config import MAX_TRAIN_SEED
    from tracked_env.agents.train import EVAL_SEED_OFFSET

    drawn = np.random.default_rng([seed, 0x1D]).permutation(MAX_TRAIN_SEED + 1)
    return drawn[drawn != seed + EVAL_SEED_OFFSET][:n]


# -- collection (one task per episode; each process keeps its env) ---------------------

_WORKER: dict = {}


def _init_worker(
    env_id: str,
    cost_penalty: float,
    env_kwargs: dict,
    expert: str,
    learner,
    mix_seed: int,
    torch_threads: int,
    action_space: str = "continuous",
    failure_cost: str = "step",
) -> None:
    """Build this process's env, continuous even for a lattice learner (make_env ignores
    SIGINT: restored when run in-process)."""
    import torch as th

    from tracked_env.agents.envs import make_env
    from tracked_env.agents.wrappers import LatticeMoves

    previous = signal.getsignal(signal.SIGINT)
    env = make_env(env_id, cost_penalty, "continuous", failure_cost, **env_kwargs)
    if _WORKER.get("in_process"):
        signal.signal(signal.SIGINT, previous)
    th.set_num_threads(torch_threads)
    if learner is not None and not isinstance(learner[0], th.nn.Module):  # sent as its parts
        (cls, params, weights), vec_normalize = learner
        policy = cls(**params)
        policy.load_state_dict(weights)
        learner = policy, vec_normalize
    if learner is not None:
        learner[0].set_training_mode(False)
    _WORKER.update(
        env=env,
        expert=expert,
        learner=learner,
        mix_seed=mix_seed,
        lattice=LatticeMoves(env) if action_space == "lattice" else None,
    )


def _collect_episode(seed: int, beta: float) -> EpisodeData:
    from tracked_env.baselines import make_policy
    from tracked_env.envs.episodes import run_episode

    w = _WORKER
    learner = w["learner"] if beta < 1.0 else None
    recorder = Recorder(
        make_policy(w["expert"], w["env"]),
        learner,
        beta,
        np.random.default_rng([w["mix_seed"], int(seed)]),
        w["lattice"],
    )
    ep = run_episode(w["env"], recorder, seed=int(seed), record=True)
    return EpisodeData(
        int(seed),
        np.stack(recorder.obs),
        np.stack(recorder.labels),
        np.array([s.reward for s in ep.steps]),
        np.array([float(s.info["cost"]) for s in ep.steps]),
        ep.outcome,
        recorder.learner_steps / ep.length,
    )


def collect(
    cfg: dict, seeds, beta: float = 1.0, learner=None, progress: bool = False, desc: str = "demonstrations"
) -> list[EpisodeData]:
    """One episode per reset seed of the config's training env with its ``pretrain``
    expert; ``beta`` < 1 with a ``learner`` ``(policy, vec_normalize)``: DAgger's mixture.
    ``pretrain.jobs`` > 1 runs them in that many spawned processes. Episodes come back in
    the order of ``seeds``."""
    from tqdm import tqdm

    pre = cfg["pretrain"]
    init = (
        cfg["env_id"],
        cfg["cost_penalty"],
        demo_env_kwargs(cfg),
        pre["expert"],
        learner,
        cfg["seed"],
        cfg["torch_threads"],
        cfg["action_space"],
        cfg["failure_cost"],
    )
    seeds = [int(s) for s in seeds]
    bar = dict(total=len(seeds), desc=desc, unit="episode", disable=None if progress else True)
    if pre["jobs"] == 1:
        _WORKER.clear()
        _WORKER["in_process"] = True
        _init_worker(*init)
        try:
            return [_collect_episode(s, beta) for s in tqdm(seeds, **bar)]
        finally:
            _WORKER["env"].close()
            _WORKER.clear()
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    if learner is not None:  # as SB3's BasePolicy.save stores a policy: class, arguments, weights
        policy, vec_normalize = learner
        weights = {k: v.detach().clone() for k, v in policy.state_dict().items()}
        init = (
            *init[:4],
            ((type(policy), policy._get_constructor_parameters(), weights), vec_normalize),
            *init[5:],
        )
    with ProcessPoolExecutor(
        max_workers=pre["jobs"], mp_context=get_context("spawn"), initializer=_init_worker, initargs=init
    ) as pool:
        return list(tqdm(pool.map(_collect_episode, seeds, [beta] * len(seeds)), **bar))


# -- behaviour cloning ------------------------------------------------------------------


def discounted_to_go(x: np.ndarray, gamma: float) -> np.ndarray:
    """sum_k gamma^k x[t + k] for every t (float64)."""
    out = np.empty(len(x))
    acc = 0.0
    for t in range(len(x) - 1, -1, -1):
        acc = x[t] + gamma * acc
        out[t] = acc
    return out


def set_normalization(vec_normalize, episodes: list[EpisodeData], gamma: float) -> None:
    """Put fresh ``obs_rms`` (all observations) and ``ret_rms`` (every step's running
    discounted return of the training reward, restarted per episode as VecNormalize does)
    into ``vec_normalize``."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    obs = np.concatenate([ep.obs for ep in episodes])
    obs_rms = RunningMeanStd(shape=obs.shape[1:])
    obs_rms.update(obs)
    running = []
    for ep in episodes:
        acc = 0.0
        for r in ep.rewards:
            acc = acc * gamma + r
            running.append(acc)
    ret_rms = RunningMeanStd(shape=())
    ret_rms.update(np.array(running))
    vec_normalize.obs_rms, vec_normalize.ret_rms = obs_rms, ret_rms


def fit(
    policy,
    vec_normalize,
    episodes: list[EpisodeData],
    *,
    epochs: int,
    batch_size: int,
    learning_rate: float,
    gamma: float,
    rng,
    log=None,
) -> list[dict]:
    """Fit ``policy`` (an SB3 ActorCriticPolicy) to ``episodes`` (module doc, step 2) on
    observations normalised by ``vec_normalize``; one dict of mean losses per epoch
    (``bc_loss`` [action^2], ``value_loss``, ``cost_value_loss`` when the policy has a cost
    critic), each also passed to ``log(epoch_losses)`` if given. With a Discrete action
    space ``bc_loss`` is the cross-entropy [nats] of the labels' move indices."""
    import torch as th
    from gymnasium import spaces
    from torch.nn import functional as F

    obs = th.as_tensor(
        vec_normalize.normalize_obs(np.concatenate([ep.obs for ep in episodes])), dtype=th.float32
    )
    discrete = isinstance(policy.action_space, spaces.Discrete)
    labels = th.as_tensor(
        np.concatenate([ep.labels for ep in episodes]), dtype=th.int64 if discrete else th.float32
    )
    values = th.as_tensor(
        np.concatenate(
            [discounted_to_go(vec_normalize.normalize_reward(ep.rewards), gamma) for ep in episodes]
        ),
        dtype=th.float32,
    )
    has_cost = hasattr(policy, "predict_cost_values")
    costs = th.as_tensor(
        np.concatenate([discounted_to_go(ep.costs, gamma) for ep in episodes]), dtype=th.float32
    )
    params = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimiser = th.optim.Adam(params, lr=learning_rate)
    policy.set_training_mode(True)
    history = []
    n = len(obs)
    for _ in range(epochs):
        sums = {"bc_loss": 0.0, "value_loss": 0.0, **({"cost_value_loss": 0.0} if has_cost else {})}
        order = th.as_tensor(rng.permutation(n))
        for start in range(0, n, batch_size):
            idx = order[start : start + batch_size]
            o = obs[idx]
            if discrete:
                bc = -policy.get_distribution(o).log_prob(labels[idx]).mean()
            else:
                bc = F.mse_loss(policy.get_distribution(o).distribution.mean, labels[idx])
            losses = {
                "bc_loss": bc,
                "value_loss": F.mse_loss(policy.predict_values(o).flatten(), values[idx]),
            }
            if has_cost:
                losses["cost_value_loss"] = F.mse_loss(policy.predict_cost_values(o).flatten(), costs[idx])
            optimiser.zero_grad()
            sum(losses.values()).backward()
            optimiser.step()
            for key, value in losses.items():
                sums[key] += float(value.detach()) * len(idx)
        history.append({key: value / n for key, value in sums.items()})
        if log is not None:
            log(history[-1])
    policy.set_training_mode(False)
    return history


# -- the whole pretraining ----------------------------------------------------------------


def demo_env_kwargs(cfg: dict) -> dict:
    """The env kwargs of the demonstration and DAgger episodes: the config's ``env_kwargs``
    with ``pretrain.env_kwargs`` over them."""
    return {**cfg["env_kwargs"], **cfg["pretrain"]["env_kwargs"]}


def check_expert(cfg: dict, where: str) -> None:
    """ConfigError unless ``pretrain.expert`` is a policy of :mod:`tracked_env.baselines` for
    the config's env (``policies_for``) and ``pretrain.env_kwargs`` (checked by the env)
    leave the observation space as the training env's."""
    import gymnasium

    from tracked_env.baselines import policies_for

    env = gymnasium.make(cfg["env_id"], **cfg["env_kwargs"])
    try:
        names = policies_for(env)
        if cfg["pretrain"]["env_kwargs"]:
            try:
                demo = gymnasium.make(cfg["env_id"], **demo_env_kwargs(cfg))
            except (ConfigError, TypeError, ValueError) as err:
                raise ConfigError(f"{where}: pretrain: env_kwargs: {err}") from err
            same = demo.observation_space == env.observation_space
            demo.close()
            if not same:
                raise ConfigError(
                    f"{where}: pretrain: env_kwargs must leave the observation space as the "
                    f"training env's (keys {sorted(cfg['pretrain']['env_kwargs'])} change it)"
                )
    finally:
        env.close()
    if cfg["pretrain"]["expert"] not in names:
        raise ConfigError(
            f"{where}: pretrain: expert must be a policy of tracked_env.baselines for "
            f"{cfg['env_id']}, one of {', '.join(names)}; got {cfg['pretrain']['expert']!r}"
        )


def pretrain(model, cfg: dict, run_dir, verbose: int = 1, progress: bool = False) -> dict:
    """Pretrain ``model`` (PPO or PPOLagrangian on its VecNormalize training env) as the
    config's ``pretrain`` block says (module doc); returns a summary for meta.json:
    episodes and samples collected, the expert's and each DAgger round's success rate,
    the last epoch's losses and the wall times [s] of collection and fitting."""
    from stable_baselines3.common.logger import configure

    pre, gamma = cfg["pretrain"], cfg["gamma"]
    vec_normalize = model.get_vec_normalize_env()
    policy = model.policy
    logger = configure(str(Path(run_dir) / "tb" / "pretrain"), ["tensorboard"])
    rng = np.random.default_rng([cfg["seed"], 0xB1])
    seeds = demo_seeds(cfg["seed"], pre["episodes"] + pre["dagger_rounds"] * pre["dagger_episodes"])
    epoch = 0
    times = {"collect_s": 0.0, "fit_s": 0.0}
    summary = {"rounds": []}

    def log(losses: dict) -> None:
        nonlocal epoch
        epoch += 1
        for key, value in losses.items():
            logger.record(f"pretrain/{key}", value)
        logger.dump(epoch)
        if verbose:
            print(
                f"pretrain epoch {epoch}: " + ", ".join(f"{k} {v:.4g}" for k, v in losses.items()), flush=True
            )

    def run_round(k: int, round_seeds, beta: float, learner) -> list[EpisodeData]:
        t0 = time.perf_counter()
        got = collect(
            cfg,
            round_seeds,
            beta,
            learner,
            progress,
            desc="demonstrations" if k == 0 else f"DAgger round {k}",
        )
        times["collect_s"] += time.perf_counter() - t0
        success = float(np.mean([ep.outcome == "success" for ep in got]))
        share = float(np.mean([ep.learner_share for ep in got]))
        samples = int(sum(len(ep.obs) for ep in got))
        summary["rounds"].append(
            {
                "round": k,
                "beta": beta,
                "episodes": len(got),
                "samples": samples,
                "success_rate": success,
                "learner_share": share,
            }
        )
        for key, value in (
            ("success_rate", success),
            ("beta", beta),
            ("samples", samples),
            ("learner_share", share),
        ):
            logger.record(f"pretrain/{key}", value)
        logger.dump(epoch)
        if verbose:
            who = "expert" if learner is None else f"mixture (beta {beta:g}, learner's share {share:.2f})"
            print(
                f"pretrain round {k}: {len(got)} episodes, {samples} samples, {who} success {success:.3f}",
                flush=True,
            )
        return got

    def refit(data: list[EpisodeData]) -> dict:
        t0 = time.perf_counter()
        set_normalization(vec_normalize, data, gamma)
        losses = fit(
            policy,
            vec_normalize,
            data,
            epochs=pre["epochs"],
            batch_size=pre["batch_size"],
            learning_rate=pre["learning_rate"],
            gamma=gamma,
            rng=rng,
            log=log,
        )[-1]
        times["fit_s"] += time.perf_counter() - t0
        return losses

    data = run_round(0, seeds[: pre["episodes"]], 1.0, None)
    losses = refit(data)
    used = pre["episodes"]
    for k in range(1, pre["dagger_rounds"] + 1):
        beta = pre["dagger_beta"] if k == 1 else 0.0
        round_seeds = seeds[used : used + pre["dagger_episodes"]]
        used += pre["dagger_episodes"]
        data += run_round(k, round_seeds, beta, (policy, vec_normalize))
        losses = refit(data)
    logger.close()
    summary.update(
        episodes=len(data),
        samples=int(sum(len(ep.obs) for ep in data)),
        final_losses=losses,
        collect_s=round(times["collect_s"], 1),
        fit_s=round(times["fit_s"], 1),
    )
    return summary
