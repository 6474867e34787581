use <use_lib.scad>
echo(lib_var);
