"""``tracked-env rollout``: one episode of TrackedSoftSoil-v0 with a baseline policy, as PNG or GIF."""

from __future__ import annotations

HELP = "one TrackedSoftSoil-v0 episode with a baseline policy (last frame PNG, or GIF)"


def add_arguments(parser) -> None:
    parser.add_argument("--policy", choices=("random", "naive", "oracle"), default="oracle",
                        help="baseline policy (tracked_env.baselines)")
    parser.add_argument("--out", required=True, help=".png (last frame) or .gif (every step)")
    parser.add_argument("--seed", type=int, default=0, help="reset seed (soil and goal)")
    parser.add_argument("--soil", default=None,
                        help="force this soil (catalogue name or YAML path); default: drawn")
    parser.add_argument("--vehicle", default="kar", help="catalogue name or YAML path")
    parser.add_argument("--fps", type=float, default=4.0, help="GIF frames per second")


def run(args) -> int:
    from pathlib import Path

    from PIL import Image
    from tqdm import tqdm

    from tracked_env.baselines import make_policy
    from tracked_env.envs.soft_soil import TrackedSoftSoilEnv

    out = Path(args.out)
    if out.suffix.lower() not in (".png", ".gif"):
        raise ValueError(f"--out must end in .png or .gif, got {args.out!r}")
    if not args.fps > 0:
        raise ValueError(f"--fps [1/s] must be > 0, got {args.fps!r}")
    gif = out.suffix.lower() == ".gif"
    env = TrackedSoftSoilEnv(vehicle=args.vehicle, render_mode="rgb_array")
    policy = make_policy(args.policy, env, seed=args.seed)
    obs, info = env.reset(seed=args.seed, options={"soil": args.soil} if args.soil else None)
    frames = [env.render()] if gif else []
    terminated = truncated = False
    with tqdm(total=env.max_steps, desc=f"rollout {args.policy}", unit="step") as bar:
        while not (terminated or truncated):
            action, _ = policy.predict(obs)
            obs, reward, terminated, truncated, info = env.step(action)
            if gif:
                frames.append(env.render())
            bar.update()
    if not gif:
        frames = [env.render()]
    env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(f) for f in frames]
    if gif:
        images[0].save(out, save_all=True, append_images=images[1:],
                       duration=int(1000 / args.fps), loop=0)
    else:
        images[0].save(out)
    outcome = ("success" if info["is_success"] else info["failure"] or
               ("time limit" if env.steps >= env.max_steps else "left the arena"))
    print(f"{args.policy} on {info['soil']}: {outcome} after {env.steps} steps -> {out}")
    return 0
