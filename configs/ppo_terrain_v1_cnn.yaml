# configs/ppo_terrain_v1.yaml on the Dict observation: SB3's MultiInputPolicy with the agents
# layer's small CNN over each map view (agents/extractors.py, grid_cnn) beside the vector.
#   tracked-env train --config configs/ppo_terrain_v1_cnn.yaml
base: ppo_terrain_v1.yaml
env_kwargs:
  soils: null
  observation_format: dict    # {"vector": float32 Box, "map": uint8 image (2, 37, 37),
                              #  "near_map": uint8 image (2, 41, 41)}
policy: MultiInputPolicy
policy_kwargs:
  net_arch: [128, 128]
  features_extractor_class: grid_cnn
  features_extractor_kwargs: {cnn_channels: 16, cnn_features: 64}
