// hull, intersection and difference together
difference() {
    hull() { cylinder(r = 5, h = 2); translate([12, 0, 0]) sphere(r = 3); }
    intersection() { translate([6, 0, 0]) cube(4, center = true); sphere(r = 30, $fn = 12); }
}
