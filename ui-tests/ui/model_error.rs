pkm::parallel_robot!(mod r = inline "robot r;
pose { z: length; }
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = Lx;
    branch max;
}");
fn main() {}
