# Dry sand (Land Locomotion Lab, LLL): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.025 m:
# loose sand, typical 2-2.5 cm; upper value, as Kar's K for the same sand (Table 4: c 1.04 kPa, phi 28 deg, K 0.025 m).
description: "Dry sand (Land Locomotion Lab, LLL), Wong Table 2.3"
bekker_n: 1.1                       # n, Wong Table 2.3
bekker_kc: 990.0                    # k_c = 0.99 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 1528430.0              # k_phi = 1528.43 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 1040.0                 # c = 1.04 kPa, Wong Table 2.3
friction_angle_deg: 28.0            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.025  # K, typical value (see above)
