module m(a, b = 2, c = 3) echo(a = a, b = b);
m(1);
m(1, 3);
m(b = 5, a = 4);
m();
