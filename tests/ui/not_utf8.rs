pkm::parallel_robot!(mod r = "../../../../tests/ui/not_utf8.robot");
fn main() {}
