robot tiny "two-dof test robot with a tilted base";
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
param tilt = 0 deg tolerance 0.1 mm;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = rot_y(tilt) * [px[i], 0 mm, 0 mm];
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    closure distance([x, 0 mm, z], B) = L[i];
    branch +;
}
sensor height { measures z; resolution 0.01 mm; }
