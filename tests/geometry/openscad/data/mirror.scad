// mirroring (negative determinant) of a twisted extrusion and of a 3D union
mirror([1, 0, 0]) {
    linear_extrude(height = 10, twist = 45) polygon([[0, 0], [8, 0], [3, 6]]);
    mirror([0, 1, 1]) translate([0, 0, -2]) cylinder(h = 4, r1 = 3, r2 = 1);
}
