robot tiny "two-dof test robot with point parameters";
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
param b[2] = [[-150 mm, 0 mm, 0 mm], [0 deg, 0 deg, 0 deg]];
param c = [0 mm, 0 mm, 10 mm];
chain i in 1..2 {
    let P = b[i] + c;
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    closure distance([x, 0 mm, z], B) = L[i];
    branch +;
}
sensor height { measures z; resolution 0.01 mm; }
