"""The speed profiles of docs/soft_soil_v1_speed.png: on TrackedSoftSoil-v1, the shipped v0
policy (its own observation: ``observe_headroom=False``), the shipped v1 policy and the
ramp-aware oracle on the same held-out episode: the vehicle's speed [m/s] (V_min plus each
traversed step's a_x dt; x: where the episode failed) and the larger track utilisation
|F| / F_max [-] of each step over time [s].

    python benchmarks/v1_speed_profiles.py [--seed 2000019] [--out docs/soft_soil_v1_speed.png]
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tracked_env  # noqa: E402,F401  (registers the envs)
from tracked_env.agents.policy import PPOPolicy  # noqa: E402
from tracked_env.baselines import make_policy  # noqa: E402
from tracked_env.envs.episodes import run_episode  # noqa: E402


def build_parser() -> argparse.ArgumentParser:
    """The command line of this script (main() parses with it; tests/docs checks the
    commands the docs show with it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seed",
        type=int,
        default=2_000_019,
        help="reset seed (default: a held-out episode on a soft Kar sand)",
    )
    parser.add_argument("--out", default="docs/soft_soil_v1_speed.png", help="PNG path")
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    drivers = (
        ("v0 policy (soft_soil)", {"observe_headroom": False}, lambda env: PPOPolicy.pretrained("soft_soil")),
        ("v1 policy (soft_soil_v1)", {}, lambda env: PPOPolicy.pretrained("soft_soil_v1")),
        ("ramp-aware oracle", {}, lambda env: make_policy("oracle", env)),
    )
    fig, (ax_v, ax_u) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for label, kwargs, build in drivers:
        env = gym.make("TrackedSoftSoil-v1", **kwargs)
        ep = run_episode(env, build(env), seed=args.seed, record=True)
        dt = env.unwrapped.dt_s
        t, v = [0.0], [env.unwrapped.speed_min_m_s]  # the vehicle's speed at each step's end
        for s in ep.steps:
            if s.info["failure"] is None:
                t.append(t[-1] + dt)
                v.append(v[-1] + s.info["acceleration_m_s2"] * dt)
        (line,) = ax_v.plot(t, v, marker=".", label=f"{label}: {ep.outcome} after {ep.length} s")
        if ep.outcome != "success":
            ax_v.plot(t[-1], v[-1], "x", ms=10, mew=2, color=line.get_color())
        util = [
            max(s.info["verdict"]["utilisation_outer"] or 0.0, s.info["verdict"]["utilisation_inner"] or 0.0)
            if s.info["failure"] is None
            else 1.0
            for s in ep.steps
        ]
        ax_u.plot([dt * (k + 1) for k in range(len(util))], util, marker=".", color=line.get_color())
        env.close()
    ax_v.set_ylabel("vehicle speed [m/s]")
    ax_v.legend(fontsize=8)
    ax_v.set_title(
        f"TrackedSoftSoil-v1, reset seed {args.seed} ({ep.soil_name}): speed changes cost thrust", fontsize=10
    )
    ax_u.axhline(1.0, color="k", lw=0.8, ls="--")
    ax_u.set_ylabel("larger track utilisation [-]\n(1 on a failed step)")
    ax_u.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"-> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
