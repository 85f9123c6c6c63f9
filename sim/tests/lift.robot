// A one-motor lift without redundant sensors: `pkm-sim` must refuse it with a clear message.
robot lift;
pose { z: length; }
chain 1 {
    actuator q prismatic;
    closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = 0.5 m;
    branch max;
}
