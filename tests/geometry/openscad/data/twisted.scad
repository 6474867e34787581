// a twisted, tapered star with a hole (default slices), the hole via polygon paths
n = 7;
outer = [for (i = [0 : 2 * n - 1]) (i % 2 == 0 ? 12 : 6) * [cos(180 * i / n), sin(180 * i / n)]];
hole = [for (i = [0 : 5]) 2.5 * [cos(60 * i), sin(60 * i)]];
linear_extrude(height = 20, twist = 60, scale = 0.7)
    polygon(concat(outer, hole), paths = [[for (i = [0 : 2 * n - 1]) i],
                                          [for (i = [0 : 5]) 2 * n + i]]);
