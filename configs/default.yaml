# The default configuration of roomex.
#
# Defaults live in code only (the Options structs in stages/*.h and pipeline/explorer.h):
# this file repeats none of their values. Copy it and uncomment a key to change it; a key
# that is left out keeps its default. Keys are the C++ field names; units are in the
# names (_m metres, _deg degrees, _m2 square metres). Every key is checked: an unknown
# key, a value of the wrong type or a value out of range is an error naming the key.

# sensor: the scanner. Either a file name, looked up next to this file and then in
# sensors/ (".yaml" is appended there), or an inline map of sensor keys:
#   name, model (spinning | pan_tilt), mount_height_m, min_range_m, max_range_m,
#   range_noise_sigma_m, azimuth_min_deg, azimuth_max_deg, azimuth_step_deg,
#   beam_elevations_deg (a list; overrides elevation_min/max/step),
#   elevation_min_deg, elevation_max_deg, elevation_step_deg
sensor: scanner360

# register: each scan's pose refined against a local map of the scans before it (PCL
# point-to-plane ICP by default, GICP or NDT), seeded by the reported pose and the last correction;
# a fit with too little overlap, a poor residual or a jump larger than the odometry can
# explain keeps the reported pose. Off by default (explore --drift turns it on).
#   enabled (true | false), method (gicp | ndt | point_to_plane), odometry (true | false),
#   voxel_m, map_radius_m, map_max_points, max_correspondence_m,
#   fine_correspondence_m, coarse_factor, near_retry (true | false),
#   prefer_near_fit (true | false), near_overlap_slack, max_iterations, ndt_resolution_m, inlier_m, min_overlap, max_rmse_m, max_jump_m,
#   max_jump_per_m, max_jump_rad, max_jump_rad_per_m, max_jump_rad_per_rad, yaw_seeds
# register:

# slice: height bands cut out of each 3D scan and turned into range profiles.
#   num_directions, half_band_m, room_band_min_m, room_band_max_m,
#   obstacle_min_m, obstacle_max_m, max_range_m
# slice:

# vectorize: range profile -> straight segments (Hough seeds, eq. 1 grouping, eq. 2 fit).
#   delta_rho_m, pixel_m, hough_theta_deg, hough_votes, hough_min_length_m,
#   hough_max_gap_m, min_points, min_length_m, max_point_gap_m
# vectorize:

# polygon: measurement polygon P_i and exploration polygon EP_i with its jump edges.
#   corner_join_m, keep_unsegmented_points (true | false), min_jump_edge_m,
#   jump_chain_turn_deg (0 = only collinear jump pieces join), min_area_m2,
#   tile_m (0 = EP in one piece)
# polygon:

# grid: occupancy grid of the explored map for path planning.
#   resolution_m, robot_radius_m, margin_m, clearance_tolerance_m, clearance_cap_m, max_cells
# grid:

# plan: shortest paths on the grid.
#   start_snap_m, escape_m, unknown_is_free, squeeze_m, squeeze_cost
# plan:

# nbv2d: the 2D next best view of eq. 3, I_j = k1 / d_j + k2 * sum_i alpha_ij.
#   candidate_distance_m, search_step_m, search_max_m, k1, k2, visited_radius_m,
#   min_path_m, closed_probe_m, min_open_fraction, unreachable_retries, fallback_radius_m,
#   peek_gain_m, unbacked_edge_m, exact_path_m, min_gain_m2
# nbv2d:

# rooms: room detection, Algorithm 1 of paper section 3 (lambda = doorway_m,
#   A_min = min_area_m2).
#   doorway_m, min_area_m2, wall_height_m, min_line_m, max_known_overlap, max_turn_deg,
#   max_outside_m, join_m, split_m, min_explored_fraction, window_m,
#   collinear_door_m (0 = off: the paper's lambda alone)
# rooms:

# grid_rooms: the second room detector, a watershed of the explored grid's clearance;
# at the end, every room's outline grown over the furniture that stands in it, and the
# stretches of one corridor merged into one room.
#   enabled (true | false), door_width_m, min_area_m2, min_new_fraction,
#   min_prominence_m, corridor_elongation, walls_only (true | false), simplify_cells,
#   cell_m, window_m, furniture_reach_m, check_wall_loops (true | false),
#   leftover_rooms (true | false), merge_min_elongation, merge_max_widening
# grid_rooms:

# voxel: the room model of paper section 4 (OctoMap; the paper's 0.2 m = 0.008 m^3).
#   voxel_size_m, xy_margin_m, ceiling_margin_m, floor_snap_m, prob_hit, prob_miss,
#   max_voxels
# voxel:

# body: the robot's collision body for the 3D reachability check (FCL).
#   shape (cylinder | box), radius_m, length_m, width_m, height_m, floor_clearance_m
# body:

# nbv3d: the 3D next best view; criterion seen (the paper's, V_min = min_visible_voxels)
# or density (surface sampled at target_spacing_m, V_min = min_density_gain).
#   criterion (seen | density), target_spacing_m, min_visible_voxels, min_density_gain,
#   candidate_step_m, coarse_step_m, max_view_range_m, headings, revisit_radius_m,
#   threads
# nbv3d:

# room_entry: where to stand to enter a detected room not yet visited.
#   step_cells, spent_radius_m, path_weight, max_attempts
# room_entry:

# dense: the accumulated, voxel-filtered point cloud of every scan, in tiles of tile_m
# that wait on disk (the run folder's dense_tiles/) once no scan has added to them for
# spill_after_scans scans (later additions to such a tile are appended in turn). All
# tiles in memory stay under memory_max_mb (48): past it, those left alone longest go to
# disk sooner.
#   voxel_size_m, tile_m, spill_after_scans, memory_max_mb
# dense:

# explore: the executive.
#   mode (rooms | 2d | global3d), max_scans (0 = no fixed limit), auto_scans_per_m2,
#   max_scans_per_room, rooms_in_3d (true | false), max_goal_repeats, stall_scans,
#   stall_min_area_m2
# explore:
