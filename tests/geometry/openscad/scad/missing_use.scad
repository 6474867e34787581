use <no_such_lib.scad>
cube(1);
