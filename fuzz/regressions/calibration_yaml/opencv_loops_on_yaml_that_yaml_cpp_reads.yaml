%YAML:1.0
 data: [ 1. ]
D-*--
i ope