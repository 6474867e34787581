n = 8;
pts = [for (i = [0:n - 1], a = i * 360 / n) [cos(a), sin(a)] * (i % 2 == 0 ? 10 : 5)];
polygon(pts);
v = [for (i = [0:5]) if (i % 2 == 0) let(s = i * i) s];
echo(v = v);
module star(k) linear_extrude(height = k) polygon(pts);
star(2);
