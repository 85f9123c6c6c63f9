robot head "four unknowns tied";
pose { x: length; }
passive a: length;
passive b: length;
passive c: length;
passive d: length;
// A chain of equations ties all four: one block of four unknowns.
constraint a + b = x;
constraint b + c = x;
constraint c + d = x;
constraint d + a * a / 1 m = x;
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, 0 m], [x + a, 0 m, 0 m]) = q;
    branch max;
}
