# LETE sand: Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.01 m:
# firm sand, typical 1 cm (dense: k_phi 5301 kN/m^(n+2), phi 31.1 deg).
description: "LETE sand, Wong Table 2.3"
bekker_n: 0.79                     # n, Wong Table 2.3
bekker_kc: 102000.0                # k_c = 102 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 5301000.0             # k_phi = 5301 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 1300.0                # c = 1.3 kPa, Wong Table 2.3
friction_angle_deg: 31.1           # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.01  # K, typical value (see above)
