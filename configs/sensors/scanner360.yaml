# A 360-degree spinning 3D scanner, as in the paper's simulation: beams every degree
# from -60 to +70 degrees elevation, rotating a full turn in 0.5 degree steps.
name: scanner360
model: spinning
mount_height_m: 1.0
min_range_m: 0.3
max_range_m: 30.0
range_noise_sigma_m: 0.005
azimuth_min_deg: -180.0
azimuth_max_deg: 180.0
azimuth_step_deg: 0.5
elevation_min_deg: -60.0
elevation_max_deg: 70.0
elevation_step_deg: 1.0
