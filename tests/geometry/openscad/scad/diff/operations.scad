union() { cube(1); sphere(1); }
difference() { cube(3, center = true); sphere(2); }
intersection() { cube(3, center = true); sphere(2); }
hull() { cube(1); translate([5, 0, 0]) sphere(1); }
render() cube(2);
group() { cube(3); }
linear_extrude(height = 10) square(1);
linear_extrude(5, center = true) circle(2);
linear_extrude(height = 25, twist = 15) circle(3);
linear_extrude(height = 25, twist = -90, slices = 7, scale = 0.5, $fn = 16) square(2);
linear_extrude(height = 5, scale = [2, 3]) square(1);
linear_extrude() square(1);
rotate_extrude() translate([5, 0]) circle(1);
rotate_extrude(angle = 90, $fn = 24) translate([5, 0]) square(1);
rotate_extrude(angle = 400) translate([5, 0]) square(1);
projection() sphere(3);
projection(cut = true) sphere(3);
translate([0, 0, 0], $fn = 5) circle(1);
