//! Keeps ARCHITECTURE.md honest: its crate table lists exactly the crates of the workspace.

#[test]
fn architecture_lists_exactly_the_workspace_crates() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let arch = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let toml = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let members: Vec<String> = toml
        .lines()
        .find(|l| l.trim_start().starts_with("members"))
        .unwrap()
        .split('"')
        .skip(1)
        .step_by(2)
        .map(|s| s.to_string())
        .collect();
    let table = arch.split("## Crates").nth(1).unwrap().split("\n## ").next().unwrap();
    let listed: Vec<String> = table
        .lines()
        .filter(|l| l.starts_with("| `crates/"))
        .map(|l| l.split('`').nth(1).unwrap().to_string())
        .collect();
    let mut a = members.clone();
    a.sort();
    let mut b = listed.clone();
    b.sort();
    assert_eq!(a, b, "ARCHITECTURE.md lists {listed:?}, the workspace has {members:?}");
    for m in &members {
        assert!(root.join(m).join("Cargo.toml").exists(), "{m} has no Cargo.toml");
    }
}

/// rerun (an 18-minute cold build) stays in one crate, so the engine builds and tests without
/// it; anyhow stays in the CLI.
#[test]
fn rerun_only_in_flexcut_rerun_and_anyhow_only_in_the_cli() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let dir = entry.unwrap().path();
        let toml = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        let deps: Vec<&str> = toml.split("[dependencies]").nth(1).unwrap_or("").lines().map(|l| l.split(['.', ' ', '=']).next().unwrap_or("")).collect();
        assert_eq!(deps.contains(&"rerun"), name == "flexcut-rerun", "{name}: rerun belongs to flexcut-rerun only");
        assert!(!deps.contains(&"anyhow"), "{name}: anyhow belongs to the CLI only");
    }
}
