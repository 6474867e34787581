translate([1, 2, 3]) cube(1);
translate([1, 2]) cube(1);
rotate([10, 20, 30]) cube(1);
rotate([0, 90, 0]) cube(1);
rotate([90]) cube(1);
rotate(45) cube(1);
rotate(45, [1, 1, 0]) cube(1);
rotate(a = 30, v = [0, 1, 0]) cube(1);
scale(2) cube(1);
scale([1, 2, 3]) cube(1);
scale([2, 3]) cube(1);
mirror([1, 0, 0]) cube(1);
mirror([1, 1, 0]) cube(1);
multmatrix([[1, 0, 0, 5], [0, 1, 0, 6], [0, 0, 1, 7]]) cube(1);
multmatrix(m = [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) cube(1);
translate([0, 0, 1]) { a = 2; cube(a); sphere(a); }
