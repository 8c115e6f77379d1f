cam0:
  camera_model: pinhole
  intrinsics: [458.6, 457.3, 367.2, 248.4]
  distortion_model: radtan
  distortion_coeffs: [-0.28, 0.07, 0.0002, 0.00002]
  resolution: [752, 480]
  T_cam_imu:
  - [0.0148, -0.9998, 0.0041, -0.0216]
  - [0.9998, 0.0148, 0.0257, -0.0647]
  - [-0.0257, 0.0045, 0.9997, 0.0098]
  - [0, 0, 0, 1]
cam1:
  camera_model: omni
  intrinsics: [0.8, 260.0, 260.0, 320.0, 240.0]
  distortion_model: radtan
  distortion_coeffs: [0.0, 0.0, 0.0, 0.0]
  resolution: [640, 480]
  T_cn_cnm1:
  - [1, 0, 0, -0.11]
  - [0, 1, 0, 0]
  - [0, 0, 1, 0]
  - [0, 0, 0, 1]
