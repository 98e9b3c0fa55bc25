# Al-Milli et al. (2010), Table 4 (soil properties for dry sand according to Kar); docs/model.md §6.
# No Bekker set: motion resistance from the cone index.
description: "Dry sand (Al-Milli et al. 2010, Table 4, after Kar)"
cone_index_pa: 828000.0             # CI = 828 kPa, Table 4
cohesion_pa: 1040.0                 # c, Table 4
friction_angle_deg: 28.0            # phi, Table 4
shear_deformation_modulus_m: 0.025  # K, Table 4
