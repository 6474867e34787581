// 2D booleans (run through OpenSCAD's Clipper grid) under a centred, sliced, twisted extrusion
linear_extrude(height = 6, center = true, twist = 25, slices = 3)
    difference() {
        union() { circle(r = 10 / 3, $fn = 7); translate([2, 0]) square([3, 1 / 3 * 7]); }
        circle(r = 1, $fn = 5);
    }
