# Al-Milli et al. (2010), Table 5 (soil properties for dry sandy loam according to Ehlert); docs/model.md §6.
# No Bekker set: motion resistance from the cone index.
description: "Dry sandy loam (Al-Milli et al. 2010, Table 5, after Ehlert)"
cone_index_pa: 814000.0             # CI = 814 kPa, Table 5
cohesion_pa: 0.0                    # c, Table 5
friction_angle_deg: 25.0            # phi, Table 5
shear_deformation_modulus_m: 0.025  # K, Table 5
