//! Reading model files and running the macro's pipeline on them.

use std::path::{Path, PathBuf};

use pkm_codegen::passes::differentiate::Kinematics;
use pkm_dsl::ir::Model;
use proc_macro2::TokenStream;
use quote::format_ident;

/// Why a model file could not be read or compiled.
#[derive(Debug, thiserror::Error)]
pub enum SourceError {
    /// The file cannot be read.
    #[error("cannot read model file `{}`: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The file system's error.
        source: std::io::Error,
    },
    /// The file is not UTF-8.
    #[error("model file `{}` is not UTF-8 (invalid byte at offset {offset})", path.display())]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The first invalid byte.
        offset: usize,
    },
    /// The module name given is not an identifier.
    #[error("`{0}` is not a Rust identifier")]
    NotAnIdentifier(String),
    /// The model's diagnostics, rendered as the macro reports them in its `compile_error!`.
    #[error("{0}")]
    Diagnostics(String),
    /// The expansion does not parse as a Rust file (a code-generator bug).
    #[error("internal error: the expansion is not valid Rust: {0}")]
    InvalidExpansion(#[source] syn::Error),
}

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
    /// [`SourceError`] (one line) when the file cannot be read, is not UTF-8, or `name` is not
    /// an identifier.
    pub fn read(path: &Path, name: Option<&str>) -> Result<Self, SourceError> {
        let display = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| SourceError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| SourceError::NotUtf8 {
            path: path.to_path_buf(),
            offset: e.utf8_error().valid_up_to(),
        })?;
        let module = match name {
            Some(n) => syn::parse_str::<syn::Ident>(n)
                .map_err(|_| SourceError::NotAnIdentifier(n.to_owned()))?,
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
    /// [`SourceError::Diagnostics`]: the same text the macro reports in its `compile_error!`.
    pub fn tokens(&self) -> Result<TokenStream, SourceError> {
        let vis: syn::Visibility = syn::parse_quote!(pub);
        pkm_codegen::expand::compile_source(&self.text, &self.display, &vis, &self.module, None)
            .map_err(SourceError::Diagnostics)
    }

    /// The expansion as formatted Rust source (prettyplease).
    ///
    /// # Errors
    /// The rendered diagnostics, or [`SourceError::InvalidExpansion`].
    pub fn expand(&self) -> Result<String, SourceError> {
        let tokens = self.tokens()?;
        let file = syn::parse2::<syn::File>(tokens).map_err(SourceError::InvalidExpansion)?;
        Ok(prettyplease::unparse(&file))
    }

    /// The IR and the derived kinematics.
    ///
    /// # Errors
    /// The rendered diagnostics, as [`tokens`](Self::tokens) would report them.
    pub fn compile(&self) -> Result<(Model, Kinematics), SourceError> {
        pkm_codegen::pipeline::front_end(&self.text, &self.display)
            .map_err(SourceError::Diagnostics)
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
    let dependent: Vec<&str> = model
        .dependent_coordinates()
        .map(|(_, v)| v.name.as_str())
        .collect();
    let passive = model.implicit.len() - dependent.len();
    let mut pose = pose.join(", ");
    if !dependent.is_empty() {
        pose = format!("{pose}; dependent {}", dependent.join(", "));
    }
    if passive > 0 {
        pose = format!(
            "{pose}; {passive} passive variable{}",
            if passive == 1 { "" } else { "s" }
        );
    }
    format!(
        "{}: ok: robot `{}`, {} dof ({}), {} chains ({kinds}), {} redundant sensor{}, {} parameter slots, {} graph nodes",
        src.display,
        model.name,
        kin.n,
        pose,
        model.chains.len(),
        kin.r,
        if kin.r == 1 { "" } else { "s" },
        model.param_slots,
        kin.graph.len()
    )
}

/// The compiler's notes: each chain whose IKM has no closed form and is solved numerically,
/// and why (`pkmc check` prints them under the summary).
pub fn numeric_chain_notes(model: &Model, kin: &Kinematics) -> Vec<String> {
    model
        .chains
        .iter()
        .zip(&kin.ikm)
        .filter_map(|(chain, solution)| match *solution {
            pkm_codegen::passes::ikm::ChainSolution::Numeric { reason, .. } => Some(format!(
                "note: chain {} is solved numerically ({}): the {} root of `{}` in its range",
                chain.number,
                reason.describe(&chain.joint_name),
                match solution.numeric().map(|s| s.side) {
                    Some(pkm::__private::RootSide::Lowest) => "lowest",
                    _ => "highest",
                },
                chain.joint_name
            )),
            _ => None,
        })
        .collect()
}

/// One note per block of implicit unknowns: which are solved, from how many equations, and how.
pub fn implicit_notes(kin: &Kinematics) -> Vec<String> {
    let closed = kin.implicit.closed.iter().map(|c| {
        format!(
            "note: `{}` is solved in closed form (its one constraint is linear in it)",
            c.name
        )
    });
    kin.implicit
        .blocks
        .iter()
        .map(|b| {
            let names: Vec<String> = b.names.iter().map(|n| format!("`{n}`")).collect();
            let m = b.names.len();
            format!(
                "note: {} {} solved numerically from {m} constraint equation{} at run time (a damped Newton iteration; derivatives by implicit differentiation)",
                names.join(", "),
                if m == 1 { "is" } else { "are" },
                if m == 1 { "" } else { "s" },
            )
        })
        .chain(closed)
        .collect()
}
