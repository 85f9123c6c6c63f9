robot tiny "two-dof test robot";
pose { x: length; z: length; }
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i], 0 mm, 0 mm];
    actuator q revolute;
    // A length equated with an angle.
    closure dot([x, 0 mm, z] - P, ex) = q;
    branch +;
}
sensor height { measures z; resolution 0.01 mm; }
