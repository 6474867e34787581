module c2() { echo(nc = $children); children(1); children(0); }
c2() { cube(1); x = 1; sphere(x); cylinder(); }
module all() children();
all() { cube(2); sphere(2); }
module pick() children([0, 2]);
pick() { cube(3); sphere(3); cylinder(3); }
module none() { echo(n = $children); }
none();
