robot tiny "two-dof test robot";
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i], 0 mm, 0 mm];
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    // A scalar equation of the arm alone: it never reaches the platform.
    closure norm(B) = L[i];
    branch +;
}
sensor height { measures z; resolution 0.01 mm; }
