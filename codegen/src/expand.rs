//! The macro's entry, as a plain function so tests, benches and the CLI can call it: input
//! tokens -> (path | inline source) -> model text -> [`pipeline`](crate::pipeline) -> module
//! tokens.
//! Every failure becomes a `compile_error!` at the path literal plus a module with the same
//! public names: the [stand-in](crate::emit::stand_in) of the model's shape, or a generic stub when the
//! model did not parse that far; so one model mistake gives one error.

use crate::emit::{self, stand_in};
pub use crate::pipeline::compile_source;
use proc_macro2::{Span, TokenStream};
use quote::quote;
use syn::parse::{Parse, ParseStream};
use syn::{Ident, LitStr, Token, Visibility};

/// `vis mod name = "path"` or `vis mod name = inline "source"`.
pub struct Input {
    /// Outer attributes (e.g. doc comments) put on the generated module.
    pub attrs: Vec<syn::Attribute>,
    /// Visibility of the generated module.
    pub vis: Visibility,
    /// Module name.
    pub name: Ident,
    /// Path literal or inline source literal.
    pub lit: LitStr,
    /// Whether `lit` is the model source itself.
    pub inline: bool,
}

impl Parse for Input {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = syn::Attribute::parse_outer(input)?;
        let vis: Visibility = input.parse()?;
        input.parse::<Token![mod]>()?;
        let name: Ident = input.parse()?;
        input.parse::<Token![=]>()?;
        let inline = if input.peek(Ident) {
            let kw: Ident = input.parse()?;
            if kw != "inline" {
                return Err(syn::Error::new(
                    kw.span(),
                    "expected a path string or `inline \"...\"`",
                ));
            }
            true
        } else {
            false
        };
        let lit: LitStr = input.parse()?;
        if !input.is_empty() {
            return Err(input.error("unexpected tokens after the model path"));
        }
        Ok(Input {
            attrs,
            vis,
            name,
            lit,
            inline,
        })
    }
}

/// A model that failed: the message, where rustc should point, and the model text if it was
/// read.
struct Failure {
    message: String,
    span: Span,
    source: Option<String>,
}

/// Expand `parallel_robot!(...)`. `manifest_dir` is the invoking crate's directory (from
/// `CARGO_MANIFEST_DIR`); model paths are relative to it.
pub fn expand(input: TokenStream, manifest_dir: Option<&str>) -> TokenStream {
    let input: Input = match syn::parse2(input) {
        Ok(i) => i,
        Err(e) => return e.to_compile_error(),
    };
    match try_expand(&input, manifest_dir) {
        Ok(tokens) => tokens,
        Err(f) => {
            let msg = f.message;
            let err = quote::quote_spanned!(f.span=> ::core::compile_error!{ #msg });
            let attrs = &input.attrs;
            let stub = f
                .source
                .as_deref()
                .and_then(|source| stand_in_module(source, &input))
                .map(|module| quote!(#(#attrs)* #module))
                .unwrap_or_else(|| emit::stub::module(attrs, &input.vis, &input.name));
            quote!(#err #stub)
        }
    }
}

/// Model source and its display name, and the absolute path to anchor, if from a file.
pub fn read_model(
    input: &Input,
    manifest_dir: Option<&str>,
) -> Result<(String, String, Option<String>), String> {
    if input.inline {
        return Ok((input.lit.value(), format!("<inline {}>", input.name), None));
    }
    let rel = input.lit.value();
    let path = std::path::Path::new(&rel);
    if path.is_absolute() {
        return Err(format!(
            "model path `{rel}` is absolute\n  = hint: write it relative to the crate's Cargo.toml, e.g. \"../robots/h4.robot\", so the crate builds on any machine"
        ));
    }
    let Some(dir) = manifest_dir else {
        return Err("CARGO_MANIFEST_DIR is not set: cannot resolve the model path\n  = hint: build with cargo".into());
    };
    let full = std::path::Path::new(dir).join(path);
    if full.is_dir() {
        return Err(format!(
            "model path `{rel}` is a directory\n  = hint: name a .robot file, e.g. \"{}/h4.robot\"",
            rel.trim_end_matches('/')
        ));
    }
    let bytes = std::fs::read(&full).map_err(|e| {
        format!(
            "cannot read model file `{rel}`: {e}\n  = note: resolved to {}\n  = hint: paths are relative to the directory of the crate's Cargo.toml",
            full.display()
        )
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        format!("model file `{rel}` is not UTF-8 (invalid byte at offset {})\n  = hint: save the file as UTF-8", e.utf8_error().valid_up_to())
    })?;
    let anchor = std::fs::canonicalize(&full).unwrap_or(full);
    Ok((text, rel, Some(anchor.to_string_lossy().into_owned())))
}

fn try_expand(input: &Input, manifest_dir: Option<&str>) -> Result<TokenStream, Failure> {
    let span = input.lit.span();
    let (source, display, anchor) = read_model(input, manifest_dir).map_err(|message| Failure {
        message,
        span,
        source: None,
    })?;
    compile_source(
        &source,
        &display,
        &input.vis,
        &input.name,
        anchor.as_deref(),
    )
    .map_err(|message| Failure {
        message,
        span,
        source: Some(source),
    })
}

/// The module of the failed model's [stand-in](crate::emit::stand_in), or `None` when its shape did
/// not parse far enough (then the generic stub serves).
fn stand_in_module(source: &str, input: &Input) -> Option<TokenStream> {
    let text = stand_in::stand_in_source(&stand_in::shape_of(source))?;
    compile_source(&text, "<stand-in>", &input.vis, &input.name, None).ok()
}
