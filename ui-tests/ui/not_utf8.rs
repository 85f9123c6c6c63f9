pkm::parallel_robot!(mod r = "../../../../ui-tests/ui/not_utf8.robot");
fn main() {}
