# Al-Milli et al. (2010), Table 2 (vehicle specifications taken from Chiang); docs/model.md §6.
# No CG offsets given: cg_offset_lateral_m and cg_offset_longitudinal_m default to 0.
description: "Chiang's tracked vehicle (Al-Milli et al. 2010, Table 2, after Chiang)"
mass_kg: 25500.0         # m, Table 2
cg_height_m: 1.3         # h, Table 2
tread_m: 2.54            # B, Table 2
track_length_m: 3.8      # l, Table 2
track_width_m: 0.45      # b, Table 2
sprocket_radius_m: 0.32  # r, Table 2
