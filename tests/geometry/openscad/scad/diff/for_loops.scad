for (i = [0:2]) translate([i * 10, 0, 0]) cube(i + 1);
for (i = [0:1], j = [0:1]) translate([i, j, 0]) cube(1);
for (p = [[1, 2], [3, 4]]) translate(p) sphere(1);
intersection_for (i = [0:2]) rotate([0, 0, i * 30]) cube(5, center = true);
