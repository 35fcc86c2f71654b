# ASUS Xtion Pro Live depth camera (PrimeSense PS1080, the sensor of the thesis's eye-in-hand set-up).
name: xtion
description: ASUS Xtion Pro Live structured-light depth camera, 640x480 VGA
width: 640            # pixels
height: 480           # pixels
fx: 570.3             # focal length in pixels (OpenNI's default for PrimeSense sensors)
fy: 570.3
cx: 319.5             # principal point (pixels)
cy: 239.5
min_range: 0.5        # m; the data sheet says 0.8 m, depth is returned from about 0.5 m
max_range: 3.5        # m (data sheet)
noise:
  # Same PrimeSense structured-light principle as Kinect v1, so the same model:
  # sigma(z) = a + b (z - z0)^2 (Nguyen, Izadi, Lovell, 3DIMPVT 2012).
  a: 0.0012           # m
  b: 0.0019           # 1/m
  z0: 0.4             # m
  lateral_px: 0.5     # lateral sigma in pixels
dropout:
  random: 0.01        # fraction of pixels lost at random
  grazing_start_deg: 70.0   # incidence angle where pixels start to be lost
  grazing_max_deg: 85.0     # beyond this angle no depth is returned
  edge_jump: 0.02     # m; depth step to a neighbour that marks a silhouette edge
  edge_dropout: 0.5   # probability of losing a pixel on a silhouette edge
quantization:
  enabled: false      # disparity quantisation (Khoshelham & Elberink 2012)
  baseline: 0.075     # m
  disparity_step_px: 0.125
