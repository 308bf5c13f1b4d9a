%YAML:1.0
---
# A made-up pinhole camera for ViSP's cube/ sequence (384x288), which comes without a
# calibration: the contact sheet and overlay show where the points were, not how good h is.
image_width: 384
image_height: 288
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 600., 0., 191.5, 0., 600., 143.5, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
