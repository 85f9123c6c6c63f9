robot r;
pose { x: length; y: length; z: length; }
body platform = frame([x, y, z], rot_z(0 deg));
chain i in 1..3 {
    actuator q prismatic;
    closure distance([0 m, 0 m, 0 m], platform * [0.1, 0, 0]) = q;
    branch max;
}
