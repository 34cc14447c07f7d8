# A Velodyne VLP-16: 16 beams from -15 to +15 degrees elevation, 2 degrees apart,
# spinning a full turn at 0.2 degree azimuth resolution.
name: vlp16
model: spinning
mount_height_m: 1.0
min_range_m: 0.4
max_range_m: 100.0
range_noise_sigma_m: 0.03
azimuth_min_deg: -180.0
azimuth_max_deg: 180.0
azimuth_step_deg: 0.2
beam_elevations_deg: [-15, -13, -11, -9, -7, -5, -3, -1, 1, 3, 5, 7, 9, 11, 13, 15]
