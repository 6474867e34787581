if (1 > 0) cube(1); else sphere(1);
if (1 < 0) cube(2); else sphere(2);
if (false) cube(3);
if (true) { cube(4); sphere(4); }
let (q = 2) cube(q);
difference() { if (false) cube(5); sphere(5); cube(0.5); }
