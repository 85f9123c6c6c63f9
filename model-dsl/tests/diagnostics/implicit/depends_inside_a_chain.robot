robot head "depends in a chain";
pose { x: length; }
chain 1 {
    depends { y: length; }
    actuator q prismatic;
    closure distance([0 m, 0 m, 0 m], [x, 0 m, 0 m]) = q;
    branch max;
}
