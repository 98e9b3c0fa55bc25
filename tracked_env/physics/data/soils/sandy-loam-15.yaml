# Sandy loam, 15 % moisture (LLL): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.025 m:
# loam, typical 2-2.5 cm; upper value, as Ehlert's sandy loam (Table 5, K 0.025 m).
description: "Sandy loam, 15 % moisture (LLL), Wong Table 2.3"
bekker_n: 0.7                       # n, Wong Table 2.3
bekker_kc: 5270.0                   # k_c = 5.27 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 1515040.0              # k_phi = 1515.04 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 1720.0                 # c = 1.72 kPa, Wong Table 2.3
friction_angle_deg: 29.0            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.025  # K, typical value (see above)
