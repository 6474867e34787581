*cube(1);
%cube(2);
#cube(3);
sphere(1);
difference() { *cube(5); sphere(2); }
difference() { %cube(5); sphere(3); cube(1); }
