//! End-to-end macro errors through rustc (trybuild). `TRYBUILD=overwrite cargo test -p
//! pkm-ui-tests --test ui` refreshes the expected `.stderr` files after a deliberate change.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.pass("ui/pass/*.rs");
    t.compile_fail("ui/*.rs");
}
