module outer() {
    function sq(x) = x * x;
    module inner(v) cube(sq(v));
    w = 3;
    inner(w);
}
outer();
