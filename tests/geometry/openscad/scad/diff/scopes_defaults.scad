module show(s) echo(s = s);
module m(r) { r2 = r * 2; show(r2); function g(t) = t + r; echo(g = g(1)); }
m(5);
c = 10;
function h(x) = x + c;
echo(h(1));
module p(v = c) echo(pv = v);
p();
module q() { c = 20; p(); echo(qh = h(1)); }
q();
