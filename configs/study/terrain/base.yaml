# The return-cost study on TrackedTerrain-v0 (docs/results.md): every variant trains
# configs/ppo_terrain_curriculum.yaml's recipe (200k steps of easy terrain, then 200k of the
# default terrain, route hint, observations unnormalised), 2 seeds each, the seeds in parallel:
#   tracked-env train --config configs/study/terrain/<variant>.yaml --seeds 0 1 --jobs 2
#   tracked-env evaluate --run runs/<variant>
base: ../../ppo_terrain_curriculum.yaml
