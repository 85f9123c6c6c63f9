robot tiny "two-dof test robot";
pose { x: length; z: length; }
param L[2] = 400 mm;
param l = 200 mm;
const px = [-150 mm, 150 mm];
chain i in 1..2 {
    let P = [px[i], 0 mm, 0 mm];
    actuator q revolute;
    let B = P + l * [cos(q), 0, -sin(q)];
    let A = [x, 0 mm, z];
    closure distance(A, B) = L[i];
    branch where dot(cross(B - P, A - P), ey) > 0;
}
check ikm at [0 deg, -300 mm] = [10 deg, 10 deg] within 0.01 deg;
