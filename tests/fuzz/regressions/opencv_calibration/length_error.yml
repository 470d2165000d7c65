%YAML:1.0
---
camera_name: cam1
image_width: 8
image_height: 6
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 10., 0., 4., 0., 10., 3., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.2000000000000000e-01, 0., 0., 1.0000000000000000e-03, 0. ]
Rotation: !!opencv-matrix
   rows: 3
   : 1
   dt: d
   data: [ 0., 0., 0. ]
Translation: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0., 1., 0. ]
metres_per_unit: 1.0000000000000000e-03
