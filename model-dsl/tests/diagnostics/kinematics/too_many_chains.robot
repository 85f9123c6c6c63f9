robot tiny "one-dof robot with a second actuated chain";
pose { z: length; }
chain i in 1..2 {
    actuator q prismatic;
    closure distance([0 mm, 0 mm, z], [100 mm * i, 0 mm, q]) = 300 mm;
    branch max;
}
