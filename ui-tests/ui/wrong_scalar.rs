use pkm::robots::h4;
fn main() {
    let p = h4::Params::<i32>::nominal();
    let _ = p;
}
