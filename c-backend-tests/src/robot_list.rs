/// The emitted robots: (name, model file relative to the workspace root).
pub const ROBOTS: [(&str, &str); 10] = [
    ("h4", "robots/h4.robot"),
    ("h4_rich", "robots/h4_rich.robot"),
    ("delta", "robots/delta.robot"),
    ("linear_delta", "robots/linear_delta.robot"),
    ("gough_stewart", "robots/gough_stewart.robot"),
    ("helical_delta", "robots/helical_delta.robot"),
    ("elbow_3rrr", "robots/elbow_3rrr.robot"),
    ("tricept", "robots/tricept.robot"),
    ("three_prs", "robots/three_prs.robot"),
    ("five_bar", "examples/custom-robot/robot/five_bar.robot"),
];
