// SM-465 assembled: the start of the disassembly (mainshaft in line with its bores).
include <sm465_lib.scad>

translate([-85, 0, 227.5]) rotate([0, 90, 0]) primary_shaft_assembly();
translate([165, 0, 112.5]) rotate([0, 90, 180]) secondary_shaft_assembly();
case();
