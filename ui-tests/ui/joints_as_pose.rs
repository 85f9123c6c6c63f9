use pkm::robots::h4;
fn main() -> Result<(), pkm::Error> {
    let p = h4::Params::<f64>::nominal();
    let x = h4::Pose::new(0.0, 0.0, -0.4, 0.0);
    let q = h4::ikm(&p, &x)?;
    let _ = h4::ikm(&p, &q)?;
    Ok(())
}
