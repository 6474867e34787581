// SM-465 idealized transmission: library of parts.
// Written from shared/spec/sm465-model.md. Units: mm, degrees.
// Every rotating part is built along its local +Z axis, starting at z = 0.
// No $fn/$fa/$fs is set here: OpenSCAD's defaults ($fn = 0, $fa = 12, $fs = 2) hold.

plate = 25;            // plate thickness everywhere
case_length = 280;     // X
case_width = 210;      // Y
case_height = 300;
shaft_length = 330;
shaft_radius = 18;
bore_radius = 40;
mainshaft_bore_z = 227.5;
countershaft_bore_z = 112.5;

gear_color = [1.0, 1.0, 1.0, 0.95];
collar_color = [0.6, 0.6, 0.8, 0.85];
ring_color = "#c4ba21";
case_color = [0.5, 0.5, 1.0, 0.45];

// ---- profiles ------------------------------------------------------------------

// Vertex i of an n-vertex tooth profile lies at angle 360*i/n, radius R[i mod len(R)].
function tooth_points(n, radii) =
    [for (i = [0 : n - 1], a = 360 * i / n) radii[i % len(radii)] * [cos(a), sin(a)]];

module tooth_profile(n, radii) {
    polygon(tooth_points(n, radii));
}

module helical_gear(r) {
    color(gear_color)
        linear_extrude(height = 25, twist = 15)
            tooth_profile(100, [0.9 * r, r, r, 0.9 * r]);
}

module straight_gear(r) {
    color(gear_color)
        linear_extrude(height = 25)
            tooth_profile(100, [0.9 * r, r, r, 0.9 * r]);
}

module synchro_ring(r) {
    color(ring_color)
        linear_extrude(height = 8)
            tooth_profile(200, [r, 0.95 * r, 0.95 * r, r]);
}

// Three stacked solids of revolution, 30 tall: frustum 0.9r -> r over 10.5,
// cylinder 0.8r over 9, frustum r -> 0.9r over 10.5.
module collar(r) {
    color(collar_color) {
        cylinder(h = 10.5, r1 = 0.9 * r, r2 = r);
        translate([0, 0, 10.5]) cylinder(h = 9, r = 0.8 * r);
        translate([0, 0, 19.5]) cylinder(h = 10.5, r1 = r, r2 = 0.9 * r);
    }
}

// A shaft of length L with a centre hole drilled into each end face: each hole is cut
// by a cylinder 0.1*L long that starts 0.01 outside its end face.
module shaft(L, r = shaft_radius) {
    hole_r = 9;
    hole_len = 0.1 * L;
    color("gray")
        difference() {
            cylinder(h = L, r = r);
            translate([0, 0, -0.01]) cylinder(h = hole_len, r = hole_r);
            translate([0, 0, L + 0.01 - hole_len]) cylinder(h = hole_len, r = hole_r);
        }
}

// ---- the mainshaft (moving body) -------------------------------------------------

module primary_shaft_assembly() {
    shaft(shaft_length);
    translate([0, 0, 20])  synchro_ring(45);   // 3-4
    translate([0, 0, 28])  collar(60);         // 3-4
    translate([0, 0, 58])  synchro_ring(45);   // 3-4
    translate([0, 0, 66])  helical_gear(45);   // 3rd
    translate([0, 0, 91])  helical_gear(53);   // 2nd
    translate([0, 0, 116]) synchro_ring(48);   // 1-2
    translate([0, 0, 124]) straight_gear(60);  // reverse driven
    translate([0, 0, 149]) collar(60);         // 1-2
    translate([0, 0, 179]) synchro_ring(48);   // 1-2
    translate([0, 0, 187]) helical_gear(65);   // 1st
}

// ---- the countershaft (static) ---------------------------------------------------
// Centre distance 115: each gear's outer radius plus its mate's equals 115.

centre_distance = 115;

module secondary_shaft_assembly() {
    shaft(shaft_length);
    translate([0, 0, 38])  helical_gear(centre_distance - 65);  // 1st: 50
    translate([0, 0, 101]) straight_gear(40);                   // reverse
    translate([0, 0, 134]) helical_gear(centre_distance - 53);  // 2nd: 62
    translate([0, 0, 159]) helical_gear(centre_distance - 45);  // 3rd: 70
    translate([0, 0, 275]) helical_gear(70);                    // counter (drive)
}

// ---- the case (static, open on top) ------------------------------------------------

module bore_pair(x) {
    for (z = [mainshaft_bore_z, countershaft_bore_z])
        translate([x, 0, z]) rotate([0, 90, 0])
            cylinder(h = plate + 2, r = bore_radius, center = true);
}

module end_plate(x) {
    difference() {
        translate([x, 0, 150]) cube([plate, case_width, 325], center = true);
        bore_pair(x);
    }
}

module side_plate(y) {
    difference() {
        translate([0, y, 162.49]) cube([case_length, plate, case_height], center = true);
        translate([-70, y, 102.49]) cube([98, 30, 135], center = true);   // PTO window
    }
}

module case() {
    color(case_color) {
        cube([case_length, case_width, plate], center = true);   // base
        end_plate(152.49);     // rear
        end_plate(-152.49);    // front
        side_plate(-92.5);     // left
        side_plate(92.5);      // right
    }
}
