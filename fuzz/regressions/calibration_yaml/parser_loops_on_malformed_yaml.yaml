%YAML:1.0
 data: [ 1. ]
D---
image_wid~cv-matrix
   rows: n
   cols: 32(  dt: d
   data: [ 1. ]
D2: !!ope