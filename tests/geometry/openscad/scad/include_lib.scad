// Included with `include`: its top-level statements run at the include site.
inc_var = 3;
module inc_m() sphere(inc_var);
echo("include_lib top level");
cube(inc_var);
