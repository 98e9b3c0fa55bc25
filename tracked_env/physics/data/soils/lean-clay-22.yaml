# Lean clay, 22 % moisture (WES): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.006 m:
# compact clay, typical 0.6 cm (firm: c 68.95 kPa).
description: "Lean clay, 22 % moisture (WES), Wong Table 2.3"
bekker_n: 0.2                       # n, Wong Table 2.3
bekker_kc: 16430.0                  # k_c = 16.43 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 1724690.0              # k_phi = 1724.69 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 68950.0                # c = 68.95 kPa, Wong Table 2.3
friction_angle_deg: 20.0            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.006  # K, typical value (see above)
