# Al-Milli et al. (2010), Table 3 (King's test vehicle, cm converted to m); docs/model.md §6.
description: "King's College test rig (Al-Milli et al. 2010, Table 3)"
mass_kg: 2.5                    # m, Table 3
cg_height_m: 0.0762             # h = 7.62 cm, Table 3
tread_m: 0.2286                 # B = 22.86 cm, Table 3
track_length_m: 0.19            # l = 19.00 cm, Table 3
track_width_m: 0.0508           # b = 5.08 cm, Table 3
sprocket_radius_m: 0.0349       # r = 3.49 cm, Table 3
cg_offset_lateral_m: 0.0        # c_x = 0 cm, Table 3
cg_offset_longitudinal_m: 0.02  # c_y = 2.00 cm, Table 3
