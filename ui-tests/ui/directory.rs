pkm::parallel_robot!(mod r = ".");
fn main() {}
