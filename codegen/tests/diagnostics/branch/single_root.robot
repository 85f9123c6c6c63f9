robot slider "one-dof axis whose closure is linear in the joint";
pose { z: length; }
chain 1 {
    actuator q prismatic;
    closure distance([q, 0 m, 0 m], [z, 0.3 m, 0 m]) = q + 0.5 m;
    branch where q > 0 mm;
}
