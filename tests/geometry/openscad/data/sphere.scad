// default fragments: 30 per ring, 15 rings
sphere(r = 10);
