%YAML:1.0
---Úõ–’age_wid|h:°. ]
T: 
 --
image_wid|h:°. ]
T: 
   cols:ÿußÿÿÿÿ@ÿÿÿ. ]
