//! Reading model files and running the macro's pipeline on them.

use std::path::Path;

use pkm_codegen::passes::differentiate::Kinematics;
use pkm_dsl::ir::Model;
use proc_macro2::TokenStream;
use quote::format_ident;

/// A model file's text and the name diagnostics call it by.
#[derive(Clone, Debug)]
pub struct Source {
    /// The model text.
    pub text: String,
    /// The file name as given on the command line (diagnostics show it).
    pub display: String,
    /// The module name the expansion uses (`pub mod NAME { .. }`).
    pub module: syn::Ident,
}

impl Source {
    /// Read `path`. The module name is the file stem (made an identifier), unless `name` is
    /// given.
    ///
    /// # Errors
    /// A one-line message when the file cannot be read, is not UTF-8, or `name` is not an
    /// identifier.
    pub fn read(path: &Path, name: Option<&str>) -> Result<Self, String> {
        let display = path.display().to_string();
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read model file `{display}`: {e}"))?;
        let text = String::from_utf8(bytes).map_err(|e| {
            format!(
                "model file `{display}` is not UTF-8 (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            )
        })?;
        let module = match name {
            Some(n) => syn::parse_str::<syn::Ident>(n)
                .map_err(|_| format!("`{n}` is not a Rust identifier"))?,
            None => module_ident(path),
        };
        Ok(Self {
            text,
            display,
            module,
        })
    }

    /// From text (for tests and benches): `display` names it in diagnostics.
    pub fn inline(text: &str, display: &str, module: &str) -> Self {
        Self {
            text: text.to_owned(),
            display: display.to_owned(),
            module: syn::parse_str(module).unwrap_or_else(|_| format_ident!("robot")),
        }
    }

    /// The module tokens `pub mod NAME { .. }` exactly as `pkm::parallel_robot!` produces them
    /// (without the `include_bytes!` anchor, so the expansion does not name a local path).
    ///
    /// # Errors
    /// The rendered diagnostics, the same text the macro reports in its `compile_error!`.
    pub fn tokens(&self) -> Result<TokenStream, String> {
        let vis: syn::Visibility = syn::parse_quote!(pub);
        pkm_codegen::expand::compile_source(&self.text, &self.display, &vis, &self.module, None)
    }

    /// The expansion as formatted Rust source (prettyplease).
    ///
    /// # Errors
    /// The rendered diagnostics, or a message if the tokens do not parse as a Rust file
    /// (a code-generator bug).
    pub fn expand(&self) -> Result<String, String> {
        let tokens = self.tokens()?;
        let file = syn::parse2::<syn::File>(tokens)
            .map_err(|e| format!("internal error: the expansion is not valid Rust: {e}"))?;
        Ok(prettyplease::unparse(&file))
    }

    /// The IR and the derived kinematics.
    ///
    /// # Errors
    /// The rendered diagnostics, as [`tokens`](Self::tokens) would report them.
    pub fn compile(&self) -> Result<(Model, Kinematics), String> {
        pkm_codegen::pipeline::front_end(&self.text, &self.display)
    }
}

/// The file stem of `path` as an identifier (`robots/gough_stewart.robot` -> `gough_stewart`);
/// characters that cannot be in one become `_`, and `robot` stands in for an empty stem.
pub fn module_ident(path: &Path) -> syn::Ident {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut name: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if name.starts_with(|c: char| c.is_ascii_digit()) {
        name.insert(0, '_');
    }
    syn::parse_str::<syn::Ident>(&name).unwrap_or_else(|_| format_ident!("robot"))
}

/// A one-line summary of a model that compiled.
pub fn summary(src: &Source, model: &Model, kin: &Kinematics) -> String {
    let pose: Vec<&str> = model.pose.iter().map(|v| v.name.as_str()).collect();
    let revolute = model
        .chains
        .iter()
        .filter(|c| c.actuator == pkm_dsl::ir::ActuatorKind::Revolute)
        .count();
    let prismatic = model.chains.len() - revolute;
    let kinds = match (revolute, prismatic) {
        (r, 0) => format!("{r} revolute"),
        (0, p) => format!("{p} prismatic"),
        (r, p) => format!("{r} revolute, {p} prismatic"),
    };
    format!(
        "{}: ok: robot `{}`, {} dof ({}), {} chains ({kinds}), {} redundant sensor{}, {} parameter slots, {} graph nodes",
        src.display,
        model.name,
        kin.n,
        pose.join(", "),
        model.chains.len(),
        kin.r,
        if kin.r == 1 { "" } else { "s" },
        model.param_slots,
        kin.graph.len()
    )
}
