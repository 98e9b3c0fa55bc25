"""The held-out evaluation set, and every policy driven through it.

The evaluation set is the same for every run: seeds from ``EVAL_SEED_BASE`` on (above
every training seed; ``seed_base`` moves it), and the env's default soil distribution,
whatever soils the run trained on. Its episodes (:func:`evaluation_episodes`) are split into

- ``drawn``: the soil is drawn (and perturbed) by the env from its default
  distribution, and
- ``held-out``: the soil is forced to one of ``HELD_OUT_SOILS``, catalogue soils
  outside the default distribution (the report flags any the run trained on).

On ``TrackedTerrain-v0`` the soil changes along the path, so a split forces a patch
palette instead (the env's ``soils=``, an :attr:`EvalEpisode.palette`): ``drawn`` episodes
generate their terrain from the env's default palette, ``held-out`` ones from a palette of
``HELD_OUT_SOILS`` (equal weights), and ``--soils`` gives the palette of every episode.

The evaluation env takes the run's env_kwargs except ``TRAINING_ONLY_KWARGS``
(training soils and reward weights): the observation, the dynamics and the episode
rules stay those the policy was trained with. On TrackedTerrain-v0 the episodes are those
with a safe route (``TERRAIN_EVAL_KWARGS``: the detour check on). On an env with a task bank
(the TrackedTerrain*-v1 levels) episode k is task k of the bank's test split (``test``:
maps no training run has seen, each verified by the planner), or, with ``--soils``, a
terrain drawn with that palette and verified on the fly (``task_bank=None``: the planner's
full search at every reset, about 1 s each), and with ``--seed-base`` given the env's own
palette drawn from each seed in the same way (maps outside the bank). Episodes run through the env layer's one
episode runner, :func:`tracked_env.envs.episodes.run_episode` (recording every step).
"""

from __future__ import annotations

from dataclasses import dataclass

from tracked_env.envs.episodes import Episode, run_episode
from tracked_env.registration import ENV_IDS as REGISTERED_IDS
from tracked_env.registration import env_entry, env_family

EVAL_SEED_BASE = 2_000_000
"""Episode k of the evaluation set resets with seed EVAL_SEED_BASE + k (training seeds
are at most agents.config.MAX_TRAIN_SEED plus agents.train.EVAL_SEED_OFFSET)."""

TRAINING_ONLY_KWARGS = (
    "soils",
    "soil_perturbation",
    "progress_weight_per_m",
    "time_penalty_per_s",
    "success_bonus",
    "failure_penalty",
)
"""Env kwargs of a run that the evaluation leaves at their defaults: the training soil
distribution and the reward weights (the evaluation's metrics do not use the reward)."""

TERRAIN_EVAL_KWARGS = {"detour_check": "planner"}
"""On TrackedTerrain-v0 the evaluation keeps only episodes with a safe route (the env's
detour check, docs/environment.md "The detour check"): the distribution of the env's
calibration, on which the planner's success is the reference. A run trained without the
check (the env's default, for fast resets) is evaluated with it."""

HELD_OUT_SOILS = ("sandy-loam-22", "heavy-clay-40", "lete-sand", "upland-sandy-loam-51")
"""Catalogue soils outside the env's default soil distribution (evaluation only)."""

DEFAULT_EPISODES = 200
HELD_OUT_SHARE = 0.25
"""Share of the default evaluation episodes on HELD_OUT_SOILS."""

SOFT_SOIL_ENV, TERRAIN_ENV = "TrackedSoftSoil-v0", "TrackedTerrain-v0"
"""The default env ids of the two families (``tracked_env.registration.FAMILIES``)."""
ENV_IDS = REGISTERED_IDS
"""The envs the evaluation runs on: every registered id (``tracked_env.registration.ENVS``)."""


def has_task_bank(env_kwargs: dict) -> bool:
    """Whether evaluation env kwargs (``evaluation_env_kwargs``'s) name a task bank."""
    return env_kwargs.get("task_bank") is not None


def is_terrain(env_id: str) -> bool:
    """True when ``env_id`` is of the terrain family (its episodes force patch palettes, its
    baselines add the planner); ValueError naming the registered ids for an unknown one."""
    return env_family(env_id) == "terrain"


SPLIT_DESCRIPTIONS = {
    "drawn": "soil drawn from the env's default distribution",
    "held-out": "soil forced to one of HELD_OUT_SOILS",
    "given": "soil forced by --soils",
}
PALETTE_SPLIT_DESCRIPTIONS = {
    "drawn": "terrain drawn with the env's default patch palette",
    "held-out": "terrain drawn with the patch palette HELD_OUT_SOILS",
    "given": "terrain drawn with the patch palette given by --soils",
    "test": "the task bank's test split (maps unseen in training)",
    "seeded": "terrain drawn from each reset seed, outside the task bank, verified on the fly",
}
"""The splits on TrackedTerrain-v0, where an episode forces a palette, not a soil."""


@dataclass(frozen=True)
class EvalEpisode:
    """One evaluation episode: index, reset seed, forced soil (None: drawn by the env),
    split (a key of ``SPLIT_DESCRIPTIONS``) and, on TrackedTerrain-v0, the forced patch
    palette (the env's ``soils=``: soil names or YAML paths; None: the env's default)."""

    index: int
    seed: int
    soil: str | None
    split: str
    palette: tuple | None = None
    task: int | None = None
    """On an env with a task bank, the index of the test split's task (None: none)."""

    @property
    def options(self) -> dict | None:
        """The env's reset options for this episode."""
        if self.task is not None:
            return {"task": self.task}
        return {"soil": self.soil} if self.soil else None

    def env_kwargs(self, env_kwargs: dict) -> dict:
        """The evaluation env's kwargs for this episode: ``env_kwargs``, with a forced palette
        ``soils=`` it, and on an env with a task bank, unless the episode is one of its tasks,
        no bank: the episode is drawn from its seed and verified on the fly."""
        fly = self.task is None and has_task_bank(env_kwargs)
        if self.palette is None and not fly:
            return env_kwargs
        return {
            **env_kwargs,
            **({"soils": list(self.palette)} if self.palette is not None else {}),
            **({"task_bank": None} if fly else {}),
        }


@dataclass(frozen=True)
class PolicyEpisode:
    """What one policy did in one evaluation episode (the env's recorded Episode)."""

    policy: str
    episode: EvalEpisode
    run: Episode
    terrain_palette: tuple = ()
    """On TrackedTerrain-v0 the palette (``Soil`` records) of the episode's terrain; empty
    on TrackedSoftSoil-v0."""


def evaluation_episodes(
    n: int = DEFAULT_EPISODES, soils=None, seed_base: int | None = None, env_id: str = SOFT_SOIL_ENV
) -> list[EvalEpisode]:
    """The fixed evaluation set: ``n`` episodes with seeds ``seed_base + k`` (None:
    ``EVAL_SEED_BASE``).

    Without ``soils``: the first ``n - round(HELD_OUT_SHARE n)`` episodes draw their
    soil from the env's default distribution, the rest cycle through ``HELD_OUT_SOILS``.
    With ``soils`` (names or YAML paths): every episode forces one, cycling.
    On TrackedTerrain-v0 the same splits force patch palettes: none (the env's default),
    ``HELD_OUT_SOILS``, or ``soils`` in every episode. On an env with a task bank (the
    TrackedTerrain*-v1 levels) episode k is the test split's task k; with ``soils``, or with
    ``seed_base`` given, it is drawn from its seed instead and verified on the fly
    (``"seeded"``: the env's own palette; the bank's map seeds lie below 3,000,000, so a
    ``seed_base`` from there gives maps outside it).
    """
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"episodes [-] must be an integer >= 1, got {n!r}")
    given, seed_base = seed_base is not None, EVAL_SEED_BASE if seed_base is None else seed_base
    if isinstance(seed_base, bool) or not isinstance(seed_base, int) or seed_base < 0:
        raise ValueError(f"seed_base [-] (the first reset seed) must be an integer >= 0, got {seed_base!r}")
    if is_terrain(env_id):
        if soils:
            return [
                EvalEpisode(k, seed_base + k, None, "given", tuple(str(s) for s in soils)) for k in range(n)
            ]
        if env_entry(env_id).kwargs.get("task_bank") is not None:
            if given:
                return [EvalEpisode(k, seed_base + k, None, "seeded") for k in range(n)]
            return [EvalEpisode(k, seed_base + k, None, "test", task=k) for k in range(n)]
        n_train = n - (round(HELD_OUT_SHARE * n) if n > 1 else 0)
        return [
            EvalEpisode(
                k,
                seed_base + k,
                None,
                "drawn" if k < n_train else "held-out",
                None if k < n_train else HELD_OUT_SOILS,
            )
            for k in range(n)
        ]
    if soils:
        return [EvalEpisode(k, seed_base + k, str(soils[k % len(soils)]), "given") for k in range(n)]
    n_held = round(HELD_OUT_SHARE * n) if n > 1 else 0
    n_train = n - n_held
    return [EvalEpisode(k, seed_base + k, None, "drawn") for k in range(n_train)] + [
        EvalEpisode(k, seed_base + k, HELD_OUT_SOILS[(k - n_train) % len(HELD_OUT_SOILS)], "held-out")
        for k in range(n_train, n)
    ]


def split_description(split: str, env_id: str = SOFT_SOIL_ENV) -> str:
    """What ``split`` forces on ``env_id``: a soil, or on TrackedTerrain-v0 a patch palette."""
    return (PALETTE_SPLIT_DESCRIPTIONS if is_terrain(env_id) else SPLIT_DESCRIPTIONS)[split]


def evaluation_env_kwargs(env_kwargs: dict, env_id: str = SOFT_SOIL_ENV) -> dict:
    """The run's env_kwargs without ``TRAINING_ONLY_KWARGS`` and the training split's
    ``num_maps``; on TrackedTerrain-v0 with ``TERRAIN_EVAL_KWARGS`` over them; on an env with
    a task bank its test split."""
    kwargs = {k: v for k, v in env_kwargs.items() if k not in TRAINING_ONLY_KWARGS + ("split", "num_maps")}
    if not is_terrain(env_id):
        return kwargs
    bank = {**env_entry(env_id).kwargs, **kwargs}.get("task_bank")
    if bank is not None:
        return {**kwargs, "task_bank": bank, "split": "test"}
    return {**kwargs, **TERRAIN_EVAL_KWARGS}


def training_soil_names(env_kwargs: dict, env_id: str = SOFT_SOIL_ENV) -> set[str]:
    """Names of the soils the env draws from with ``env_kwargs`` (entry names and the
    catalogue soils they are based on; on TrackedTerrain-v0 its patch palette)."""
    from tracked_env.envs.soils import soil_entry_names

    soils = env_kwargs.get("soils")
    if soils is None and is_terrain(env_id):
        from tracked_env.envs.terrain_config import default_soils

        soils = default_soils()
    return soil_entry_names(soils)


def run_policies(
    policies: dict,
    env_kwargs: dict,
    episodes: list[EvalEpisode],
    env_id: str = SOFT_SOIL_ENV,
    progress: bool = True,
) -> list[PolicyEpisode]:
    """Run each ``name -> policy factory(env)`` deterministically on all ``episodes``, each
    policy in its own env (made with ``env_kwargs``, plus ``soils=`` the episode's palette
    where it has one: an env and a policy per palette), in order.

    ``progress``: a progress bar on a terminal (tqdm disables itself otherwise).
    """
    import gymnasium
    from tqdm import tqdm

    runs = []
    with tqdm(
        total=len(policies) * len(episodes), desc="evaluating", unit="ep", disable=None if progress else True
    ) as bar:
        for name, factory in policies.items():
            made = {}  # palette -> (env, policy), made when first needed
            bar.set_postfix_str(name)
            for ep in episodes:
                if ep.palette not in made:
                    env = gymnasium.make(env_id, **ep.env_kwargs(env_kwargs))
                    made[ep.palette] = env, factory(env)
                env, policy = made[ep.palette]
                run = run_episode(
                    env, policy, seed=ep.seed, options=ep.options, deterministic=True, record=True
                )
                terrain = getattr(env.unwrapped, "terrain", None)
                runs.append(PolicyEpisode(name, ep, run, () if terrain is None else terrain.palette))
                bar.update()
            for env, _ in made.values():
                env.close()
    return runs


def episode_terrains(env_kwargs: dict, episodes: list[EvalEpisode], env_id: str = TERRAIN_ENV) -> dict:
    """``episode index -> (terrain, start pose)`` of each of ``episodes`` on TrackedTerrain-v0:
    a fresh env (``env_kwargs`` plus the episode's palette, as :func:`run_policies` makes
    it) reset with the episode's seed and options draws the same terrain and start (x [m],
    y [m], heading [rad]) as every policy's run of it."""
    import gymnasium

    out = {}
    for ep in episodes:
        env = gymnasium.make(env_id, **ep.env_kwargs(env_kwargs))
        env.reset(seed=ep.seed, options=ep.options)
        out[ep.index] = env.unwrapped.terrain, tuple(env.unwrapped.start)
        env.close()
    return out
