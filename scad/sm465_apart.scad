// SM-465 intermediate view, for illustration only: the mainshaft part-way out.
include <sm465_lib.scad>

translate([-100, 0, 347.5]) rotate([0, 115, 0]) primary_shaft_assembly();
translate([165, 0, 112.5]) rotate([0, 90, 180]) secondary_shaft_assembly();
case();
