robot tiny "two-dof test robot";
pose { x: length; z: length; }
param L[2] = 400 mm;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i], 0 mm, 0 mm];
    actuator q prismatic;
    // A point equated with a length: a general closure is a scalar equation.
    closure [x, 0 mm, z] - P = q;
    branch max;
}
sensor height { measures z; resolution 0.01 mm; }
