robot screw "one crank on a lead screw: the closure mixes q with cos q";
pose { z: length; }
chain 1 {
    actuator q revolute in -170 deg .. 170 deg;
    let B = [0.1 m * cos(q), 0.1 m * sin(q), 0.02 m * q / (360 deg)];
    closure distance([0.05 m, 0 m, z], B) = 0.3 m;
    branch where q > 0 deg;
}
