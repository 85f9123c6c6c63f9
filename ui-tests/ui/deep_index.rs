// The 30 KB model of issue 16 (`const zz = v[1][1]...;`, 10 000 indices) used to overflow
// rustc's stack through the macro; it now gets the nesting diagnostic. The model file is
// `"const v = [1, 2, 3]; const zz = v" + "[1]" * 10000 + ";\n"`.
pkm::parallel_robot!(mod r = "../../../../ui-tests/ui/deep_index.robot");
fn main() {}
