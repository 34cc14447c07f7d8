# A SICK LMS100 2D laser scanner (270 degree field of view, 0.5 degree resolution)
# nodded by a pan-tilt unit: the scan plane is tilted from -45 to +45 degrees in
# 1 degree steps to build a 3D scan.
name: sick_lms100_ptu
model: pan_tilt
mount_height_m: 1.0
min_range_m: 0.5
max_range_m: 20.0
range_noise_sigma_m: 0.012
azimuth_min_deg: -135.0
azimuth_max_deg: 135.0
azimuth_step_deg: 0.5
elevation_min_deg: -45.0
elevation_max_deg: 45.0
elevation_step_deg: 1.0
