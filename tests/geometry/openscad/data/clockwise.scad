// a clockwise outline: OpenSCAD fills it anyway
linear_extrude(height = 5, twist = -40)
    polygon([[0, 0], [0, 10], [3, 12], [10, 10], [10, 0]]);
