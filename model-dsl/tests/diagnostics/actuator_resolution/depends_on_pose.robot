robot tiny "two-dof test robot";
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i], 0 mm, 0 mm];
    actuator q revolute resolution x / l * 0.01 deg;
    let B = P + l * [cos(q), 0, -sin(q)];
    closure distance([x, 0 mm, z], B) = L[i];
    branch +;
}
