# Microsoft Kinect (v1) depth camera at QVGA (320x240): the same optics, half the pixels per axis.
name: kinect_qvga
description: Kinect v1 structured-light depth camera, 320x240 QVGA
width: 320            # pixels
height: 240           # pixels
fx: 262.5             # focal length in pixels (VGA value halved)
fy: 262.5
cx: 159.5             # principal point (pixels)
cy: 119.5
min_range: 0.5        # m; nominal 0.8 m in default mode, depth is returned from about 0.5 m
max_range: 4.0        # m
noise:
  # Axial sigma(z) = a + b (z - z0)^2 (Nguyen, Izadi, Lovell, 3DIMPVT 2012).
  a: 0.0012           # m
  b: 0.0019           # 1/m
  z0: 0.4             # m
  lateral_px: 0.25    # lateral sigma in pixels (half the VGA value: pixels are twice as large)
dropout:
  random: 0.01        # fraction of pixels lost at random (speckle holes)
  grazing_start_deg: 70.0   # incidence angle where pixels start to be lost
  grazing_max_deg: 85.0     # beyond this angle no depth is returned
  edge_jump: 0.02     # m; depth step to a neighbour that marks a silhouette edge
  edge_dropout: 0.5   # probability of losing a pixel on a silhouette edge (projector shadow)
quantization:
  # Disparity quantisation: depth steps of z^2 * step / (fx * baseline) (Khoshelham & Elberink 2012).
  enabled: false
  baseline: 0.075     # m, projector to IR camera
  disparity_step_px: 0.125  # 1/8 pixel sub-pixel disparity
