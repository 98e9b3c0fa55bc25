"""RL Baselines3 Zoo as a client: configs/zoo/ppo.yml holds configs/ppo.yaml's recipe for
both envs (fast check), and the Zoo trains from it (slow: python -m rl_zoo3.train)."""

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
ENV_IDS = ("TrackedSoftSoil-v0", "TrackedSoftSoil-v1", "TrackedTerrain-v0")


def _zoo() -> dict:
    return yaml.safe_load(ZOO.read_text())


def test_zoo_file_has_the_envs_and_the_shipped_recipe():
    zoo, ppo = _zoo(), load_ppo_config(ROOT / "configs" / "ppo.yaml")
    assert set(zoo) == set(ENV_IDS)
    soft = zoo["TrackedSoftSoil-v0"]
    assert zoo["TrackedSoftSoil-v1"] == soft   # v1 takes v0's settings (the file's anchor)
    assert {k: soft[k] for k in PPO_ARGUMENTS if k in soft} == {k: ppo[k] for k in PPO_ARGUMENTS if ppo[k] is not None}
    assert (soft["n_envs"], soft["n_timesteps"], soft["normalize"]) == (ppo["n_envs"], ppo["n_timesteps"], True)
    assert soft["env_kwargs"]["failure_penalty"] == ppo["env_kwargs"]["failure_penalty"]
    assert soft["env_wrapper"] == [{"tracked_env.agents.wrappers.CostPenalty": {"penalty": ppo["cost_penalty"]}}]
    assert soft["policy_kwargs"] == (f"dict(log_std_init={ppo['policy_kwargs']['log_std_init']}, "
                                     f"net_arch={ppo['policy_kwargs']['net_arch']}, activation_fn=nn.Tanh)")
    for env_id in ENV_IDS:  # the env takes the kwargs
        gymnasium.make(env_id, **zoo[env_id]["env_kwargs"]).close()


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rl_zoo_trains_from_the_zoo_file(env_id, tmp_path):
    from stable_baselines3 import PPO

    result = subprocess.run(
        [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages", "tracked_env",
         "--conf-file", str(ZOO), "-n", "2048", "-f", str(tmp_path), "--seed", "0", "--eval-freq", "-1",
         "--vec-env", "dummy"], capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-3000:]
    (run,) = (tmp_path / "ppo").glob(f"{env_id}_*")
    model = PPO.load(run / f"{env_id}.zip", device="cpu")
    want = _zoo()[env_id]
    assert model.num_timesteps == 2048 and model.n_steps == want["n_steps"] and model.ent_coef == want["ent_coef"]
    assert model.observation_space.shape == gymnasium.make(env_id).observation_space.shape
    assert (run / env_id / "vecnormalize.pkl").is_file()  # normalize: true
    saved = yaml.load((run / env_id / "config.yml").read_text(), Loader=yaml.UnsafeLoader)  # an OrderedDict
    assert saved["env_wrapper"] == want["env_wrapper"] and saved["env_kwargs"] == want["env_kwargs"]
