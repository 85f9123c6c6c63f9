pkm::parallel_robot!(mod r = "/etc/robots/h4.robot");
fn main() {}
