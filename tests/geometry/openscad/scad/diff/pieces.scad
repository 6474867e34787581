// bodies of several disjoint pieces, each one body (one mesh, moved as one):
// a for loop of lugs, a bracket of two plates, a plate cut in two by a slot,
// a hollow ball with a loose ball in its cavity, and a top-level for loop
module lugs() for (i = [0:2]) rotate([0, 0, 120 * i]) translate([20, 0, 0]) cylinder(r = 4, h = 6);
module bracket() { cube([30, 4, 20]); translate([0, 16, 0]) cube([30, 4, 20]); }
module split_plate() difference() {
    cube([40, 20, 5]);
    translate([18, -1, -1]) cube([4, 22, 7]);
}
module rattle() {
    difference() { sphere(10, $fn = 24); sphere(8, $fn = 24); }
    rotate([10, 20, 30]) sphere(3, $fn = 12);
}
lugs();
translate([0, 60, 0]) rotate([0, 0, 30]) bracket();
translate([60, 0, 0]) rotate([0, 0, -15]) split_plate();
translate([60, 60, 10]) rattle();
for (x = [0, 12]) translate([x, -40, 0]) rotate([0, 0, 7 * x]) cylinder(r1 = 4, r2 = 2, h = 8, $fn = 9);
