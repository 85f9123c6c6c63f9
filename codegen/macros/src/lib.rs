//! `parallel_robot!`: compile a parallel-robot model file into a Rust module at build time.
//! A thin shim: all the work is in `pkm-codegen`, which tests and benches can call directly.

use proc_macro::TokenStream;

/// Compile a model file into a module of kinematics code.
///
/// ```ignore
/// pkm::parallel_robot!(pub mod h4 = "../robots/h4.robot"); // relative to Cargo.toml
/// pkm::parallel_robot!(mod tiny = inline "robot tiny; ...");
/// ```
#[proc_macro]
pub fn parallel_robot(input: TokenStream) -> TokenStream {
    let dir = std::env::var("CARGO_MANIFEST_DIR").ok();
    pkm_codegen::expand(input.into(), dir.as_deref()).into()
}
