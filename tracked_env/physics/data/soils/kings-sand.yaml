# Al-Milli et al. (2010), Table 6 (soil properties of the sand used for King's test rig); docs/model.md §6.
# The Bekker moduli are given in SI in Table 6. No cone index: motion resistance from the Bekker set.
description: "Sand of King's test rig (Al-Milli et al. 2010, Table 6)"
bekker_n: 0.6397                     # n, Table 6
bekker_kc: 6033.43                   # k_c [N/m^(n+1)], Table 6
bekker_kphi: 441627.05               # k_phi [N/m^(n+2)], Table 6
cohesion_pa: 0.0                     # c, Table 6
friction_angle_deg: 25.0             # phi, Table 6
shear_deformation_modulus_m: 0.0175  # K, Table 6
