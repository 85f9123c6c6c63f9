robot tiny "two-dof test robot";
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
const px = [-150 mm, 150 mm];
gravity [0 m/s^2, 0 m/s^2, -9.81 m/s^2];
chain i in 1..2 {
    let P = [px[i], 0 mm, 0 mm];
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    closure distance([x, 0 mm, z], B) = L[i];
    branch +;
    link inertia: 0.02 kg m^2 rotor 1e-5 kg m^2 gear 20 mm;
}
