a = 1; b = a; a = 2; echo(b = b, a = a);
