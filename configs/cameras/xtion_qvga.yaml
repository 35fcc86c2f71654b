# ASUS Xtion Pro Live at QVGA (320x240): the same optics, half the pixels per axis.
name: xtion_qvga
description: ASUS Xtion Pro Live depth camera, 320x240 QVGA
width: 320            # pixels
height: 240           # pixels
fx: 285.15            # focal length in pixels (VGA value halved)
fy: 285.15
cx: 159.5             # principal point (pixels)
cy: 119.5
min_range: 0.5        # m; the data sheet says 0.8 m, depth is returned from about 0.5 m
max_range: 3.5        # m (data sheet)
noise:
  # Same PrimeSense structured-light principle as Kinect v1, so the same model:
  # sigma(z) = a + b (z - z0)^2 (Nguyen, Izadi, Lovell, 3DIMPVT 2012).
  a: 0.0012           # m
  b: 0.0019           # 1/m
  z0: 0.4             # m
  lateral_px: 0.25    # lateral sigma in pixels (half the VGA value)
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
