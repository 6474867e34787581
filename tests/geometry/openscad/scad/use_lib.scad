// Used with `use`: only its modules and functions are imported.
lib_var = 7;
echo("use_lib top level");
function lib_f(x) = x + lib_var;
module lib_m(s = lib_var) cube(s);
cube(100);
