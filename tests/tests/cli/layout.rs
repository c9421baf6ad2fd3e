//! The system-test package lists its test binaries in tests/Cargo.toml
//! (`autotests = false`): a test file that no binary compiles would never
//! run, so every file directly under tests/tests/ is a binary's root or a
//! module (`mod name;`) of one.

use roadvib_tests::repo_root;

#[test]
fn every_test_file_is_compiled() {
    let pkg = repo_root().join("tests");
    let manifest: toml::Table =
        toml::from_str(&std::fs::read_to_string(pkg.join("Cargo.toml")).unwrap()).unwrap();
    let roots: Vec<String> = manifest["test"]
        .as_array()
        .expect("[[test]] targets")
        .iter()
        .map(|t| t["path"].as_str().expect("a [[test]] path").to_string())
        .collect();
    let root_texts: Vec<String> = roots
        .iter()
        .map(|r| std::fs::read_to_string(pkg.join(r)).unwrap_or_else(|e| panic!("{r}: {e}")))
        .collect();
    for e in std::fs::read_dir(pkg.join("tests")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        let (rel, module) = if p.is_dir() && p.join("main.rs").is_file() {
            (format!("tests/{name}/main.rs"), None)
        } else if let Some(stem) = name.strip_suffix(".rs") {
            (format!("tests/{name}"), Some(format!("mod {stem};")))
        } else {
            continue;
        };
        let compiled = roots.contains(&rel)
            || module.is_some_and(|m| root_texts.iter().any(|t| t.lines().any(|l| l.trim() == m)));
        assert!(
            compiled,
            "tests/{rel}: neither a [[test]] in tests/Cargo.toml nor a module of one"
        );
    }
}
