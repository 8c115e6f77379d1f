%YAML:1.0
---
model_type: MEI
camera_name: camera
image_width: 640
image_height: 480
mirror_parameters:
   xi: 1.6
distortion_parameters:
   k1: -0.2
   k2: 0.05
   p1: 0.0001
   p2: -0.0002
projection_parameters:
   gamma1: 700.0
   gamma2: 700.0
   u0: 320.0
   v0: 240.0
