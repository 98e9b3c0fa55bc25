# Heavy clay, 40 % moisture (WES): Wong, Theory of Ground Vehicles, Table 2.3, via docs/model.md §6.
# Wong's units converted to SI (x 1000): k_c kN/m^(n+1) -> N/m^(n+1), k_phi kN/m^(n+2) -> N/m^(n+2),
# c kPa -> Pa. No cone index: motion resistance from the Bekker set.
# K is not in Wong's table (docs/model.md §6 lists typical values); chosen 0.03 m:
# wet clay, typical 2.5-3 cm; upper value, the wettest, nearly purely cohesive clays (phi <= 10 deg).
description: "Heavy clay, 40 % moisture (WES), Wong Table 2.3"
bekker_n: 0.11                     # n, Wong Table 2.3
bekker_kc: 1840.0                  # k_c = 1.84 kN/m^(n+1), Wong Table 2.3
bekker_kphi: 103270.0              # k_phi = 103.27 kN/m^(n+2), Wong Table 2.3
cohesion_pa: 20690.0               # c = 20.69 kPa, Wong Table 2.3
friction_angle_deg: 6.0            # phi, Wong Table 2.3
shear_deformation_modulus_m: 0.03  # K, typical value (see above)
