module k() { $fn = 6; children(); }
k() echo(kfn = $fn);
module j() echo(jfn = $fn);
module jj() { $fn = 7; j(); }
jj();
function f() = $fn;
module ff() { $fn = 9; echo(ffn = f()); }
ff();
echo(top = $fn);
k() circle(1);
