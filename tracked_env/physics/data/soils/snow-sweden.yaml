# Snow (Sweden): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.025 m:
# snow, typical 2.5-3 cm; lower value (no measured value given).
description: "Snow (Sweden), Wong Table 2.3"
bekker_n: 1.44                      # n, Wong Table 2.3
bekker_kc: 10550.0                  # k_c = 10.55 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 66080.0                # k_phi = 66.08 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 6000.0                 # c = 6.0 kPa, Wong Table 2.3
friction_angle_deg: 20.7            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.025  # K, typical value (see above)
