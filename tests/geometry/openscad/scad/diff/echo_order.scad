echo("start");
x = echo("in assignment") 5;
module m() { echo("in module"); y = echo("local") 1; cube(y); }
m();
echo(x = x);
a = assert(true) 3;
echo(a);
