"""Layer 2, the Gymnasium environments: thin adapters over ``tracked_env.physics``."""
