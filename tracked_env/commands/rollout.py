"""``tracked-env rollout``: one episode of a registered env with a baseline policy, as PNG or GIF."""

from __future__ import annotations

from tracked_env.registration import ENV_IDS as ENVS
from tracked_env.registration import env_family

HELP = "one episode of a registered env with a baseline policy (PNG or GIF)"


def add_arguments(parser) -> None:
    parser.add_argument("--env", choices=ENVS, default=ENVS[0], help="the environment")
    parser.add_argument(
        "--policy",
        default="oracle",
        help="baseline policy: any name tracked_env.baselines.make_policy knows for the env (policies_for)",
    )
    parser.add_argument("--out", required=True, help=".png (last frame) or .gif (every step)")
    parser.add_argument("--seed", type=int, default=0, help="reset seed (soil/terrain and goal)")
    parser.add_argument(
        "--soil",
        default=None,
        help="TrackedSoftSoil-v0/v1 only: force this soil (catalogue name or YAML path); default: drawn",
    )
    parser.add_argument("--vehicle", default="kar", help="catalogue name or YAML path")
    parser.add_argument("--fps", type=float, default=4.0, help="GIF frames per second")


def run(args) -> int:
    from pathlib import Path

    import gymnasium as gym
    from PIL import Image

    from tracked_env.baselines import make_policy, policies_for
    from tracked_env.envs.episodes import run_episode

    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".gif"):
        raise ValueError(f"--out must end in .png or .gif, got {args.out!r}")
    if not args.fps > 0:
        raise ValueError(f"--fps [1/s] must be > 0, got {args.fps!r}")
    if args.soil is not None and env_family(args.env) != "soft_soil":
        raise ValueError(f"--soil applies to the TrackedSoftSoil envs only, not {args.env}")
    gif = out.suffix.lower() == ".gif"
    env = gym.make(args.env, vehicle=args.vehicle, render_mode="rgb_array").unwrapped
    if args.policy not in policies_for(env):
        raise ValueError(
            f"--policy must be one of {', '.join(policies_for(env))} for {args.env}, got {args.policy!r}"
        )
    policy = make_policy(args.policy, env, seed=args.seed)
    frames = []
    if gif:  # a frame after the reset and after every step
        policy = _Filmed(policy, env, frames)
    episode = run_episode(env, policy, seed=args.seed, options={"soil": args.soil} if args.soil else None)
    frames.append(env.render())
    env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f) for f in frames]
    if gif:
        images[0].save(out, save_all=True, append_images=images[1:], duration=int(1000 / args.fps), loop=0)
    else:
        images[0].save(out)
    print(
        f"{args.policy} on {args.env} ({episode.soil_name}): {episode.outcome} after "
        f"{episode.length} steps -> {out}"
    )
    return 0


class _Filmed:
    """A policy that renders the env before each of its decisions (the frames of a GIF)."""

    def __init__(self, policy, env, frames: list):
        self.policy, self.env, self.frames = policy, env, frames

    def predict(self, observation, **kwargs):
        self.frames.append(self.env.render())
        return self.policy.predict(observation, **kwargs)
