# Grenville loam, 24 % moisture: Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.025 m:
# loam, typical 2-2.5 cm; upper value, as Ehlert's sandy loam (Table 5, K 0.025 m).
description: "Grenville loam, 24 % moisture, Wong Table 2.3"
bekker_n: 1.01                      # n, Wong Table 2.3
bekker_kc: 60.0                     # k_c = 0.06 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 5880000.0              # k_phi = 5880 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 3100.0                 # c = 3.1 kPa, Wong Table 2.3
friction_angle_deg: 29.8            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.025  # K, typical value (see above)
