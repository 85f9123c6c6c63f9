// A planar 2-dof robot for tests/tests/branch_where.rs: two arms of 200 mm on motors at
// x = -150 mm and x = 150 mm, turning in the x-z plane, and forearms of 400 mm to the point
// (x, 0, z). This copy's branch: `branch -;`.
robot planar_minus;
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
    branch -;
}
