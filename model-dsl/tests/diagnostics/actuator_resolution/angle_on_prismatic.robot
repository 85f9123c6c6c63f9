robot tiny "two-dof test robot";
pose { x: length; z: length; }
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    actuator q prismatic in 0 mm .. 500 mm resolution 0.1 deg;
    let C = [px[i], 0 mm, q];
    closure distance([x, 0 mm, z], C) = 400 mm;
    branch max;
}
