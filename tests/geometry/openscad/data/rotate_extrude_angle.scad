// a partial revolution (with end caps), fragments from the profile's max x
rotate_extrude(angle = 135) translate([5, 0]) square([3, 4]);
