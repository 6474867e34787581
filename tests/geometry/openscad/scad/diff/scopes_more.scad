module m(x) { x = x + 1; echo(mx = x); }
m(1);
function f(x) = let(x = x * 2) x;
echo(f = f(3));
for (i = [1:2]) { i = i * 10; echo(fi = i); }
a = 1;
module n() { echo(na = a); a = 2; }
n();
module kids() { children(0); children(0); }
kids() { v = 3; echo(v = v); }
module cnt() echo(cc = $children);
cnt() { cube(); for (i=[0:3]) cube(); if (true) cube(); }
b = 5;
module w() { echo(wb = b); }
module w2(b = 9) w();
w2();
echo(concat("ab", [1]), len([[1, 2], 3]), [for (i = [1, 2]) each [i, -i]]);
echo([each "ab"], [each [0:2]]);
