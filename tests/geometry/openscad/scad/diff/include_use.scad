include <../include_lib.scad>
use <../use_lib.scad>
include <../sub/inner.scad>
echo(lib_f(1), inc_var, deep_offset);
lib_m();
inc_m();
inner_m();
