# Clayey soil, 38 % moisture (Thailand): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.025 m:
# wet clay, typical 2.5-3 cm; lower value (phi > 10 deg).
description: "Clayey soil, 38 % moisture (Thailand), Wong Table 2.3"
bekker_n: 0.5                       # n, Wong Table 2.3
bekker_kc: 13190.0                  # k_c = 13.19 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 692150.0               # k_phi = 692.15 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 4140.0                 # c = 4.14 kPa, Wong Table 2.3
friction_angle_deg: 13.0            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.025  # K, typical value (see above)
