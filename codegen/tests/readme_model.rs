//! The model of the README's tour compiles, and its `check ikm` reference case holds: the
//! excerpt stays a working model file as robots/h4.robot changes.

/// The README's first fenced block that starts with `robot `.
fn readme_model() -> String {
    let readme = include_str!("../../README.md");
    let fence = "```text\n";
    let start = readme
        .find(&format!("{fence}robot "))
        .expect("a model block in the README")
        + fence.len();
    let len = readme[start..].find("```").expect("its end");
    readme[start..start + len].to_string()
}

#[test]
fn the_readme_model_compiles_and_meets_its_reference_case() {
    let source = readme_model();
    assert!(
        source.contains("check ikm"),
        "the tour shows a reference case"
    );
    pkm_codegen::pipeline::front_end(&source, "README.md").unwrap_or_else(|d| panic!("{d}"));
    // A wrong reference value is caught: the check is live.
    let wrong = source.replacen("= [13.8347 deg", "= [14.8347 deg", 1);
    assert_ne!(wrong, source);
    let error = pkm_codegen::pipeline::front_end(&wrong, "README.md").err();
    assert!(
        error
            .as_deref()
            .is_some_and(|e| e.contains("chain 1 is off by")),
        "{error:?}"
    );
}
