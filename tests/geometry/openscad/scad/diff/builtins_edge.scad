echo(is_num(0/0), is_num(1/0));
x = 1;
assign(x = 5, y = x) echo(ax = x, ay = y);
echo(max(1, "a"), min([]), max([1, [2]]), abs(-0), floor(2.5), ceil(1e300));
echo(chr(0), ord("ab"), str(), concat());
echo(norm([]), cross([1,2,3],[1,2]));
echo([1,2,3] * [[1],[2],[3]]);
echo(lookup(1, []), lookup(1, [[0, 0]]));
