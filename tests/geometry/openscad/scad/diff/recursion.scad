function fact(n) = n <= 1 ? 1 : n * fact(n - 1);
echo(fact(10));
function sum(v, i = 0) = i >= len(v) ? 0 : v[i] + sum(v, i + 1);
echo(sum([1, 2, 3, 4]));
