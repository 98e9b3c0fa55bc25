# Al-Milli et al. (2010), Table 1 (vehicle specifications taken from Kar); docs/model.md §6.
# No CG offsets given: cg_offset_lateral_m and cg_offset_longitudinal_m default to 0.
description: "Kar's tracked vehicle (Al-Milli et al. 2010, Table 1, after Kar)"
mass_kg: 18144.750254841998  # m = W / g = 178000 N / 9.81 m/s^2; Table 1 gives the weight W = 178 kN
cg_height_m: 1.270           # h, Table 1
tread_m: 2.3495              # B, Table 1
track_length_m: 3.4544       # l, Table 1
track_width_m: 0.4445        # b, Table 1
sprocket_radius_m: 0.254     # r, Table 1
