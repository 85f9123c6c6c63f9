pkm::parallel_robot!(mod r = "no_such_file.robot");
fn main() {}
