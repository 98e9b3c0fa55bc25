"""RL Baselines3 Zoo as a client: configs/zoo/ppo.yml holds configs/ppo.yaml's recipe for
the soft-soil envs and configs/ppo_terrain_v1.yaml's for the TrackedTerrain-v1 levels (fast
check), and the Zoo trains from it (slow: python -m rl_zoo3.train; of the v1 levels, Easy)."""

import subprocess
import sys
from pathlib import Path

import gymnasium
import pytest
import yaml

from tracked_env.agents.config import load_ppo_config
from tracked_env.agents.train import PPO_ARGUMENTS

ROOT = Path(__file__).resolve().parents[2]
ZOO = ROOT / "configs" / "zoo" / "ppo.yml"
V1_IDS = ("TrackedTerrainEasy-v1", "TrackedTerrainMedium-v1", "TrackedTerrainHard-v1")
ENV_IDS = ("TrackedSoftSoil-v0", "TrackedSoftSoil-v1", "TrackedTerrain-v0", *V1_IDS)


def _zoo() -> dict:
    return yaml.safe_load(ZOO.read_text())


def _same_recipe(entry: dict, ppo: dict) -> None:
    """The Zoo entry holds the tracked-env config ``ppo``'s PPO settings, envs, steps,
    normalisation, failure penalty, cost penalty and policy."""
    assert {k: entry[k] for k in PPO_ARGUMENTS if k in entry} == {
        k: ppo[k] for k in PPO_ARGUMENTS if ppo[k] is not None
    }
    assert (entry["n_envs"], entry["n_timesteps"], entry["normalize"]) == (
        ppo["n_envs"],
        ppo["n_timesteps"],
        True,
    )
    assert entry["env_kwargs"]["failure_penalty"] == ppo["env_kwargs"]["failure_penalty"]
    assert entry["env_wrapper"] == [
        {"tracked_env.agents.wrappers.CostPenalty": {"penalty": ppo["cost_penalty"]}}
    ]
    pk = ppo["policy_kwargs"]
    want = f"dict(log_std_init={pk['log_std_init']}, net_arch={pk['net_arch']}, activation_fn=nn.Tanh"
    if pk["features_extractor_class"] == "dense":
        want += (
            ", features_extractor_class=importlib.import_module('tracked_env.agents.extractors')"
            ".DenseExtractor, features_extractor_kwargs="
            f"dict(features={pk['features_extractor_kwargs']['features']}, "
            "activation_fn=nn.Tanh)"
        )
    assert pk["activation_fn"] == "tanh" and entry["policy_kwargs"] == want + ")"


def test_zoo_file_has_the_envs_and_the_shipped_recipe():
    zoo = _zoo()
    assert set(zoo) == set(ENV_IDS)
    soft = zoo["TrackedSoftSoil-v0"]
    assert zoo["TrackedSoftSoil-v1"] == soft  # v1 takes v0's settings (the file's anchor)
    _same_recipe(soft, load_ppo_config(ROOT / "configs" / "ppo.yaml"))
    terrain_v1 = load_ppo_config(ROOT / "configs" / "ppo_terrain_v1.yaml")
    for env_id in V1_IDS:  # the levels share the anchor: ppo_terrain_v1.yaml's recipe, flat
        assert zoo[env_id] == zoo[V1_IDS[0]]
        _same_recipe(zoo[env_id], terrain_v1)
        assert (
            zoo[env_id]["env_kwargs"]["observation_format"] == terrain_v1["env_kwargs"]["observation_format"]
        )
    for env_id in ENV_IDS:  # the env takes the kwargs
        gymnasium.make(env_id, **zoo[env_id]["env_kwargs"]).close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS[:4])
def test_rl_zoo_trains_from_the_zoo_file(env_id, tmp_path):
    from stable_baselines3 import PPO

    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_zoo3.train",
            "--algo",
            "ppo",
            "--env",
            env_id,
            "--gym-packages",
            "tracked_env",
            "--conf-file",
            str(ZOO),
            "-n",
            "2048",
            "-f",
            str(tmp_path),
            "--seed",
            "0",
            "--eval-freq",
            "-1",
            "--vec-env",
            "dummy",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    (run,) = (tmp_path / "ppo").glob(f"{env_id}_*")
    model = PPO.load(run / f"{env_id}.zip", device="cpu")
    want = _zoo()[env_id]
    assert model.num_timesteps == model.n_steps * model.n_envs and model.n_steps == want["n_steps"]
    assert model.ent_coef == want["ent_coef"]
    assert (
        model.observation_space.shape == gymnasium.make(env_id, **want["env_kwargs"]).observation_space.shape
    )
    assert (run / env_id / "vecnormalize.pkl").is_file()  # normalize: true
    saved = yaml.load((run / env_id / "config.yml").read_text(), Loader=yaml.UnsafeLoader)  # an OrderedDict
    assert saved["env_wrapper"] == want["env_wrapper"] and saved["env_kwargs"] == want["env_kwargs"]
