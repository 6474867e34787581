x = 1;
module m() echo(mx = x);
module n() { x = 2; m(); }
n();
