pkm::parallel_robot!(mod r = inline "robot r;
pose { z: length; }
param L = 500 mmm;
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = L;
    branch +;
}
sensor s { measures z; resolution 0 mm; }");
fn main() {}
