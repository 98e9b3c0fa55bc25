"""The held-out evaluation set, and every policy driven through it.

The evaluation set is the same for every run: seeds from ``EVAL_SEED_BASE`` on (above
every training seed), and the env's default soil distribution, whatever soils the run
trained on. Its episodes (:func:`evaluation_episodes`) are split into

- ``drawn``: the soil is drawn (and perturbed) by the env from its default
  distribution, and
- ``held-out``: the soil is forced to one of ``HELD_OUT_SOILS``, catalogue soils
  outside the default distribution (the report flags any the run trained on).

The evaluation env takes the run's env_kwargs except ``TRAINING_ONLY_KWARGS``
(training soils and reward weights): the observation, the dynamics and the episode
rules stay those the policy was trained with. Episodes run through the env layer's one
episode runner, :func:`tracked_env.envs.episodes.run_episode` (recording every step).
"""

from __future__ import annotations

from dataclasses import dataclass

from tracked_env.envs.episodes import Episode, run_episode

EVAL_SEED_BASE = 2_000_000
"""Episode k of the evaluation set resets with seed EVAL_SEED_BASE + k (training seeds
are at most agents.config.MAX_TRAIN_SEED plus agents.train.EVAL_SEED_OFFSET)."""

TRAINING_ONLY_KWARGS = ("soils", "soil_perturbation", "progress_weight_per_m", "time_penalty_per_s",
                        "success_bonus", "failure_penalty")
"""Env kwargs of a run that the evaluation leaves at their defaults: the training soil
distribution and the reward weights (the evaluation's metrics do not use the reward)."""

HELD_OUT_SOILS = ("sandy-loam-22", "heavy-clay-40", "lete-sand", "upland-sandy-loam-51")
"""Catalogue soils outside the env's default soil distribution (evaluation only)."""

DEFAULT_EPISODES = 200
HELD_OUT_SHARE = 0.25
"""Share of the default evaluation episodes on HELD_OUT_SOILS."""

SPLIT_DESCRIPTIONS = {"drawn": "soil drawn from the env's default distribution",
                      "held-out": "soil forced to one of HELD_OUT_SOILS",
                      "given": "soil forced by --soils"}


@dataclass(frozen=True)
class EvalEpisode:
    """One evaluation episode: index, reset seed, forced soil (None: drawn by the env) and
    split (a key of ``SPLIT_DESCRIPTIONS``)."""

    index: int
    seed: int
    soil: str | None
    split: str

    @property
    def options(self) -> dict | None:
        """The env's reset options for this episode."""
        return {"soil": self.soil} if self.soil else None


@dataclass(frozen=True)
class PolicyEpisode:
    """What one policy did in one evaluation episode (the env's recorded Episode)."""

    policy: str
    episode: EvalEpisode
    run: Episode


def evaluation_episodes(n: int = DEFAULT_EPISODES, soils=None) -> list[EvalEpisode]:
    """The fixed evaluation set: ``n`` episodes with seeds ``EVAL_SEED_BASE + k``.

    Without ``soils``: the first ``n - round(HELD_OUT_SHARE n)`` episodes draw their
    soil from the env's default distribution, the rest cycle through ``HELD_OUT_SOILS``.
    With ``soils`` (names or YAML paths): every episode forces one, cycling.
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"episodes [-] must be an integer >= 1, got {n!r}")
    if soils:
        return [EvalEpisode(k, EVAL_SEED_BASE + k, str(soils[k % len(soils)]), "given")
                for k in range(n)]
    n_held = round(HELD_OUT_SHARE * n) if n > 1 else 0
    n_train = n - n_held
    return ([EvalEpisode(k, EVAL_SEED_BASE + k, None, "drawn") for k in range(n_train)]
            + [EvalEpisode(k, EVAL_SEED_BASE + k, HELD_OUT_SOILS[(k - n_train) % len(HELD_OUT_SOILS)],
                           "held-out") for k in range(n_train, n)])


def evaluation_env_kwargs(env_kwargs: dict) -> dict:
    """The run's env_kwargs without ``TRAINING_ONLY_KWARGS``."""
    return {k: v for k, v in env_kwargs.items() if k not in TRAINING_ONLY_KWARGS}


def training_soil_names(env_kwargs: dict) -> set[str]:
    """Names of the soils the env draws from with ``env_kwargs`` (entry names and the
    catalogue soils they are based on)."""
    from tracked_env.envs.soils import soil_entry_names

    return soil_entry_names(env_kwargs.get("soils"))


def run_policies(policies: dict, env_kwargs: dict, episodes: list[EvalEpisode],
                 env_id: str = "TrackedSoftSoil-v0", progress: bool = True) -> list[PolicyEpisode]:
    """Run each ``name -> policy factory(env)`` deterministically on all ``episodes``, each
    policy in its own env (made with ``env_kwargs``), in order.

    ``progress``: a progress bar on a terminal (tqdm disables itself otherwise).
    """
    import gymnasium
    from tqdm import tqdm

    runs = []
    with tqdm(total=len(policies) * len(episodes), desc="evaluating", unit="ep",
              disable=None if progress else True) as bar:
        for name, factory in policies.items():
            env = gymnasium.make(env_id, **env_kwargs)
            policy = factory(env)
            bar.set_postfix_str(name)
            for ep in episodes:
                run = run_episode(env, policy, seed=ep.seed, options=ep.options, deterministic=True,
                                  record=True)
                runs.append(PolicyEpisode(name, ep, run))
                bar.update()
            env.close()
    return runs
