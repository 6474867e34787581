// a full revolution of a pentagon profile, odd fragment count
rotate_extrude($fn = 41) translate([10, 0]) polygon([[0, 0], [4, 0], [4, 3], [2, 5], [0, 3]]);
