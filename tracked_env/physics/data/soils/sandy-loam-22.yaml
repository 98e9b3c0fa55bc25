# Sandy loam, 22 % moisture (LLL): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.025 m:
# loam, typical 2-2.5 cm; upper value, as Ehlert's sandy loam (Table 5, K 0.025 m).
description: "Sandy loam, 22 % moisture (LLL), Wong Table 2.3"
bekker_n: 0.2                       # n, Wong Table 2.3
bekker_kc: 2560.0                   # k_c = 2.56 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 43120.0                # k_phi = 43.12 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 1380.0                 # c = 1.38 kPa, Wong Table 2.3
friction_angle_deg: 38.0            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.025  # K, typical value (see above)
