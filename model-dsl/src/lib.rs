//! The pkm model language: model text -> tokens -> syntax tree -> validated IR, with
//! diagnostics that carry file:line:col, the source line, a caret and a hint.
//!
//! Plain library (std only), so the proc macro, a CLI and tests share it.
//!
//! ```
//! let src = "robot r; pose { z: length; }
//!            param L = 500 mm;
//!            chain 1 { actuator q prismatic; closure distance([0 m, 0 m, z], [0 m, 0.3 m, q]) = L; branch max; }";
//! let model = pkm_dsl::compile(src).expect("valid model");
//! assert_eq!(model.chains.len(), 1);
//! ```

pub mod ast;
pub mod diagnostic;
pub mod fold;
pub mod golden;
pub mod heights;
pub mod implicit_blocks;
pub mod ir;
pub mod lexer;
pub mod limits;
pub mod lower;
pub mod op;
pub mod parser;
pub mod units;
pub mod validate;

pub use diagnostic::{Diagnostic, Diagnostics, Span};
pub use ir::Model;

/// Compile model source to the validated IR, or every diagnostic found.
pub fn compile(source: &str) -> Result<Model, Diagnostics> {
    let mut errors = Vec::new();
    let tokens = lexer::lex(source, &mut errors);
    let file = parser::parse(&tokens, &mut errors);
    let model = lower::lower(&file, &mut errors);
    // Whole-model rules only make sense on a model that parsed and lowered cleanly.
    if let Some(m) = &model
        && errors.is_empty()
    {
        validate::validate(m, &mut errors);
    }
    let mut diags = Diagnostics(errors);
    diags.normalise();
    match model {
        Some(m) if diags.0.is_empty() => Ok(m),
        _ => {
            if diags.0.is_empty() {
                diags.0.push(Diagnostic::new(
                    "model could not be compiled",
                    Span::default(),
                ));
            }
            Err(diags)
        }
    }
}
