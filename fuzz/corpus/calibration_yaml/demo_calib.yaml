%YAML:1.0
---
image_width: 616
image_height: 472
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.0472145882570053e+03, 0., 3.0750000000000000e+02, 0.,
       1.0472145882570053e+03, 2.3550000000000000e+02, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
K2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.0472145882570053e+03, 0., 3.0750000000000000e+02, 0.,
       1.0472145882570053e+03, 2.3550000000000000e+02, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.4399999999999999e-01, 0., 0. ]
