cube(1);
include <no_such_file.scad>
