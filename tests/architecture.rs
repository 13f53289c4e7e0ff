//! Keeps ARCHITECTURE.md honest: its crate table lists exactly the crates of the workspace.

#[test]
fn architecture_lists_exactly_the_workspace_crates() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let arch = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let toml = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let members: Vec<String> = toml.lines().find(|l| l.trim_start().starts_with("members")).unwrap().split('"').skip(1).step_by(2).map(|s| s.to_string()).collect();
    let table = arch.split("## Crates").nth(1).unwrap().split("\n## ").next().unwrap();
    let listed: Vec<String> = table.lines().filter(|l| l.starts_with("| `crates/")).map(|l| l.split('`').nth(1).unwrap().to_string()).collect();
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

/// The flexcut crates a crate's Cargo.toml lists under [dependencies].
fn flexcut_deps(toml: &str) -> Vec<String> {
    let deps = toml.split("\n[dependencies]").nth(1).unwrap_or("").split("\n[").next().unwrap_or("");
    let mut v: Vec<String> = deps.lines().map(|l| l.split(['.', ' ', '=']).next().unwrap_or("").to_string()).filter(|n| n.starts_with("flexcut-")).collect();
    v.sort();
    v
}

/// The "depends on" column of ARCHITECTURE.md names exactly the flexcut crates each crate's
/// Cargo.toml depends on.
#[test]
fn architecture_dependency_column_matches_cargo_toml() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let arch = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let table = arch.split("## Crates").nth(1).unwrap().split("\n## ").next().unwrap();
    for line in table.lines().filter(|l| l.starts_with("| `crates/")) {
        let krate = line.split('`').nth(1).unwrap();
        let column = line.trim_end().trim_end_matches('|').rsplit('|').next().unwrap();
        let mut listed: Vec<String> = column.split([',', ' ', '(', ')']).filter(|w| w.starts_with("flexcut-")).map(|w| w.trim_end_matches(['.', ';', ':']).to_string()).collect();
        listed.sort();
        listed.dedup();
        let toml = std::fs::read_to_string(root.join(krate).join("Cargo.toml")).unwrap();
        assert_eq!(listed, flexcut_deps(&toml), "{krate}: ARCHITECTURE.md's dependency column vs its Cargo.toml");
    }
}

/// The engine builds without the FE stack: no engine crate reaches flexcut-fe or flexcut-reduce
/// through its dependencies (super-elements are read through flexcut-fxb).
#[test]
fn the_engine_does_not_depend_on_the_fe_stack() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let deps = |c: &str| flexcut_deps(&std::fs::read_to_string(root.join("crates").join(c).join("Cargo.toml")).unwrap());
    for engine in ["flexcut-model", "flexcut-dynamics", "flexcut-elements", "flexcut-cutting"] {
        let mut seen = vec![engine.to_string()];
        let mut todo = vec![engine.to_string()];
        while let Some(c) = todo.pop() {
            for d in deps(&c) {
                assert!(d != "flexcut-fe" && d != "flexcut-reduce", "{engine} reaches {d} through {c}");
                if !seen.contains(&d) {
                    seen.push(d.clone());
                    todo.push(d);
                }
            }
        }
    }
}

/// Libraries never print and never read the environment: diagnostics go through flexcut-trace
/// (the CLI installs its sink), settings through their arguments. Comments may mention them.
#[test]
fn libraries_do_not_print_or_read_the_environment() {
    // crates/*/src and the root library (src/ without main.rs and src/cli/)
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    let mut files = vec![];
    for c in std::fs::read_dir(root.join("crates")).unwrap() {
        let src = c.unwrap().path().join("src");
        let mut todo = vec![src];
        while let Some(d) = todo.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let p = e.path();
                if p.is_dir() {
                    todo.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    files.push(p);
                }
            }
        }
    }
    assert!(files.len() > 50, "only {} library sources found", files.len());
    // the root package's library: src/*.rs but main.rs (the CLI's modules are in src/cli/)
    let mut lib: Vec<_> = std::fs::read_dir(root.join("src")).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "rs") && !p.ends_with("main.rs")).collect();
    // and its module directories (src/study/, src/validation/), the CLI's src/cli/ apart
    for d in std::fs::read_dir(root.join("src")).unwrap().flatten().map(|e| e.path()).filter(|p| p.is_dir() && !p.ends_with("cli")) {
        lib.extend(std::fs::read_dir(&d).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "rs")));
    }
    assert!(lib.iter().any(|p| p.ends_with("study/nsga2.rs")), "the study module's sources are checked: {lib:?}");
    assert!(lib.len() >= 10 && lib.iter().any(|p| p.ends_with("lib.rs")), "root library sources: {lib:?}");
    for p in &lib {
        let text = std::fs::read_to_string(p).unwrap();
        if let Some(i) = text.lines().position(|l| l.contains("anyhow")) {
            found.push(format!("{}:{}: anyhow belongs to the CLI (src/main.rs, src/cli/)", p.strip_prefix(root).unwrap().display(), i + 1));
        }
    }
    files.extend(lib);
    for p in files {
        let text = std::fs::read_to_string(&p).unwrap();
        // unit tests may print what they measured
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (i, line) in code.lines().enumerate() {
            let l = line.trim_start();
            if l.starts_with("//") {
                continue;
            }
            for bad in ["println!", "eprintln!", "print!(", "eprint!(", "dbg!(", "std::env::var", "env::var_os"] {
                if l.contains(bad) {
                    found.push(format!("{}:{}: {}", p.strip_prefix(root).unwrap().display(), i + 1, l));
                }
            }
        }
    }
    assert!(found.is_empty(), "libraries print or read the environment:\n{}", found.join("\n"));
}

/// docs/parameters.md is the reference the parameter tables generate (`flexcut parameters`).
#[test]
fn the_parameter_reference_is_generated_from_the_tables() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("docs/parameters.md")).unwrap();
    assert!(doc == flexcut::parameter_reference(), "docs/parameters.md is out of date: run `flexcut parameters > docs/parameters.md`");
}

/// The string literals a factory passes as attribute keys: `a.num("k")`-style calls and arrays
/// of keys (`["kx", "ky", "kz"]`, not the `&[...]` word lists of the tables).
fn attribute_keys(src: &str) -> Vec<String> {
    let mut keys = Vec::new();
    for m in ["num", "req", "word", "vector", "has", "str", "marker_id", "marker_list", "path_opt", "line_of"] {
        for piece in src.split(&format!("a.{m}(\"")).skip(1) {
            keys.push(piece.split('"').next().unwrap().to_string());
        }
    }
    let bytes = src.as_bytes();
    for (i, _) in src.match_indices("[\"") {
        if i > 0 && bytes[i - 1] == b'&' {
            continue;
        }
        let body = &src[i + 1..i + 1 + src[i + 1..].find(']').unwrap()];
        let items: Vec<&str> = body.split(',').map(|t| t.trim().trim_matches('"')).collect();
        if items.iter().all(|t| !t.is_empty() && t.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')) {
            keys.extend(items.iter().map(|t| t.to_string()));
        }
    }
    keys
}

/// Every attribute a registered element's factory reads is in its parameter table (a key
/// outside it would panic in `Attrs`, and would be missing from the parameter reference).
#[test]
fn factories_read_only_attributes_of_their_tables() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let reg = flexcut::registry();
    let files = [
        ("spring", "crates/flexcut-elements/src/spring.rs"),
        ("bushing", "crates/flexcut-elements/src/bushing.rs"),
        ("force", "crates/flexcut-elements/src/force.rs"),
        ("cylinder", "crates/flexcut-elements/src/cylinder.rs"),
        ("track", "crates/flexcut-elements/src/track.rs"),
        ("actuator", "crates/flexcut-elements/src/actuator.rs"),
        ("motor", "crates/flexcut-elements/src/motor.rs"),
        ("load_history", "crates/flexcut-elements/src/load_history.rs"),
        ("cutting_head", "crates/flexcut-cutting/src/head.rs"),
    ];
    assert_eq!(files.len(), reg.types.len(), "a registered element type without its source file here");
    for (ty, file) in files {
        let src = std::fs::read_to_string(root.join(file)).unwrap();
        let table: Vec<&str> = reg.types[ty].1.iter().map(|p| p.name).collect();
        let keys = attribute_keys(&src);
        assert!(keys.len() >= 3, "{file}: found no attribute reads ({keys:?})");
        for k in keys {
            assert!(table.contains(&k.as_str()), "{file}: <flexcut:{ty}> reads '{k}', which is not in its parameter table {table:?}");
        }
    }
}
