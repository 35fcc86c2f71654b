# Microsoft Kinect (v1) depth camera, VGA depth stream.
name: kinect
description: Kinect v1 structured-light depth camera, 640x480 VGA
width: 640            # pixels
height: 480           # pixels
fx: 525.0             # focal length in pixels (the common ROS/OpenNI default for Kinect v1)
fy: 525.0
cx: 319.5             # principal point (pixels)
cy: 239.5
min_range: 0.5        # m; nominal 0.8 m in default mode, depth is returned from about 0.5 m
max_range: 4.0        # m
noise:
  # Axial sigma(z) = a + b (z - z0)^2 (Nguyen, Izadi, Lovell, 3DIMPVT 2012).
  a: 0.0012           # m
  b: 0.0019           # 1/m
  z0: 0.4             # m
  lateral_px: 0.5     # lateral sigma in pixels (paper: ~0.8 px, incl. edge effects modelled below)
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
