cam0:
  camera_model: pinhole
  distortion_coeffs: [-0.28000000000000003, 0.073999999999999996, 0.00020000000000000001, 1.8e-05]
  distortion_model: radtan
  intrinsics: [460, 458, 367, 248]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
    - [6.123233995736766e-17, 1, 0, -6.1232339957367663e-18]
    - [-1, 6.123233995736766e-17, 0, 0.10000000000000001]
    - [0, 0, 1, 0]
    - [0, 0, 0, 1]
  camera_model: pinhole
  distortion_coeffs: [0.01, 0.019, -0.0085000000000000006, 0.0011999999999999999]
  distortion_model: equidistant
  intrinsics: [380, 381, 510, 514]
  resolution: [1024, 1024]
  rostopic: /cam1/image_raw
