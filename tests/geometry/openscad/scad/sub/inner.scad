// Includes a file next to itself: include paths are relative to the including file.
include <deeper.scad>
module inner_m() translate([deep_offset, 0, 0]) cube(1);
