# PPO on TrackedSoftSoil-v1, where speed changes cost thrust (the rate-limited ramp,
# accel_max_m_s2 = 2 m/s^2): the recipe of the policy shipped in agents/pretrained/soft_soil_v1/.
#   tracked-env train --config configs/ppo_v1.yaml
#   tracked-env evaluate --run runs/ppo_v1
# configs/ppo.yaml (failure penalty 30, cost penalty 0.3, 32 native envs x 64 steps, 1M
# steps) on the v1 env, with one more kind of training soil (keys and units: agents/config.py).
base: ppo.yaml
env_id: TrackedSoftSoil-v1
env_kwargs:
  soils:                  # ppo.yaml's training soils, then soft states of a Bekker sandy loam
    - dry-sand            # (Wong's 15 % moisture loam with k_phi 15-60 kN/m^(n+2) and phi
    - sandy-loam-15       # 29-40 deg: mu_r 0.13-0.51 at V_min, deep sinkage with a strong
    - sandy-loam-11-michigan  # shear law): the cone-index states of ppo.yaml reach mu_r 0.42
    - sandy-loam-23-michigan  # only, and on v1 a policy trained on them speeds up and turns
    - clayey-soil-38      # where such a soil cannot carry it (docs/results.md)
    - clayey-soil-55
    - lean-clay-32
    - snow-us
    - snow-sweden
    - kar-dry-sand
    - ehlert-sandy-loam
    - {soil: kar-dry-sand, name: kar-dry-sand-soft, ranges: {cone_index_pa: [90.0e3, 150.0e3]}}
    - {soil: ehlert-sandy-loam, name: ehlert-sandy-loam-soft, ranges: {cone_index_pa: [110.0e3, 170.0e3]}}
    - {soil: kar-dry-sand, name: kar-dry-sand-wet, ranges: {cone_index_pa: [70.0e3, 95.0e3]}, weight: 6}
    - {soil: ehlert-sandy-loam, name: ehlert-sandy-loam-wet, ranges: {cone_index_pa: [85.0e3, 110.0e3]}, weight: 2}
    - {soil: sandy-loam-15, name: sandy-loam-15-soft, ranges: {bekker_kphi: [15.0e3, 60.0e3], friction_angle_deg: [29.0, 40.0]}, weight: 4}
