//! `cargo run -p pkm-codegen --example expand -- FILE.robot`: print the generated tokens.

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: expand FILE.robot");
        std::process::exit(2);
    };
    let src = std::fs::read_to_string(&path).unwrap_or_default();
    let vis: syn::Visibility = syn::parse_quote!(pub);
    let name: syn::Ident = syn::parse_quote!(robot);
    match pkm_codegen::expand::compile_source(&src, &path, &vis, &name, None) {
        Ok(t) => println!("{t}"),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
