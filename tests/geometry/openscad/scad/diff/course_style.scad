// A course-style model: parameters, helper functions, modules with defaults, loops.
teeth = 12;
module_size = 2;
pitch_r = teeth * module_size / 2;
function polar(r, a) = [r * cos(a), r * sin(a)];
function gear_points(n, r_in, r_out) =
    [for (i = [0 : 2 * n - 1], a = i * 180 / n) polar(i % 2 == 0 ? r_out : r_in, a)];
module gear(n = teeth, h = 5, twist = 0, bore = 2) {
    difference() {
        linear_extrude(height = h, twist = twist, center = false)
            polygon(gear_points(n, pitch_r - module_size, pitch_r + module_size));
        translate([0, 0, -1]) cylinder(h = h + 2, r = bore);
    }
}
module pair(gap = 1) {
    gear();
    translate([2 * pitch_r + gap, 0, 0]) rotate([0, 0, 180 / teeth]) gear(twist = -10, bore = 3);
}
color("SteelBlue", 0.8) pair();
for (k = [1 : 3]) translate([0, 30 * k, 0]) scale([1, 1, k]) gear(n = 6 + 2 * k, h = 2);
hull() for (p = [[0, 0], [10, 0], [5, 8]]) translate(concat(p, [-20])) sphere(r = 1, $fn = 8);
mirror([0, 1, 0]) translate([0, 10, 0]) cube([5, 5, 1]);
echo(pitch_r = pitch_r, pts = len(gear_points(teeth, 1, 2)));
