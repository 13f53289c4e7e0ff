//! Bad input: one test per case, each asserting the message (issue 2 acceptance). Run through
//! the command line, so the exit code and the absence of panics are checked too.

use std::path::{Path, PathBuf};
use std::process::Command;

fn flexcut(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_flexcut")).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!stderr.contains("panicked"), "flexcut panicked: {stderr}");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).to_string(), stderr)
}

const NODES: &str = "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n";
const MAT: &str = "*MATERIAL, NAME=STEEL\n*ELASTIC\n2.1e11, 0.3\n*DENSITY\n7850\n";

fn deck(dir: &Path, name: &str, body: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

fn expect_error(path: &Path, needles: &[&str]) {
    let (code, _, err) = flexcut(&["modes", path.to_str().unwrap(), "--modes", "2"]);
    assert_ne!(code, 0, "expected failure for {}", path.display());
    for n in needles {
        assert!(err.contains(n), "message should contain '{n}':\n{err}");
    }
}

#[test]
fn missing_file() {
    let (code, _, err) = flexcut(&["modes", "/nonexistent/beam.inp"]);
    assert_ne!(code, 0);
    assert!(err.contains("/nonexistent/beam.inp") && err.contains("no such file"), "{err}");
}

#[test]
fn unknown_element_type() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*ELEMENT, TYPE=C3D15, ELSET=E\n1, 1, 2, 3, 4, 5\n{MAT}"));
    expect_error(&p, &["d.inp:7", "unknown element type 'C3D15'", "C3D10"]);
}

#[test]
fn node_referenced_but_not_defined() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*ELEMENT, TYPE=C3D4, ELSET=E\n7, 1, 2, 3, 99\n{MAT}*SOLID SECTION, ELSET=E, MATERIAL=STEEL\n"));
    expect_error(&p, &["d.inp:8", "element 7 references node 99, which is not defined"]);
}

#[test]
fn missing_material() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n*SOLID SECTION, ELSET=E, MATERIAL=ALUMINIUM\n"));
    expect_error(&p, &["d.inp:9", "material 'ALUMINIUM' is not defined"]);
}

#[test]
fn material_without_density() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n*MATERIAL, NAME=S\n*ELASTIC\n2e11, 0.3\n*SOLID SECTION, ELSET=E, MATERIAL=S\n"));
    expect_error(&p, &["element 1", "material 'S' has no *DENSITY"]);
}

#[test]
fn missing_section() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n*ELEMENT, TYPE=C3D4, ELSET=F\n2, 2, 5, 3, 4\n{MAT}*SOLID SECTION, ELSET=E, MATERIAL=STEEL\n"));
    expect_error(&p, &["element 2 (C3D4) has no section assigned"]);
}

#[test]
fn inverted_element() {
    let dir = tempfile::tempdir().unwrap();
    // nodes 2 and 3 swapped: negative volume
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 3, 2, 4\n{MAT}*SOLID SECTION, ELSET=E, MATERIAL=STEEL\n"));
    expect_error(&p, &["element 1 (C3D4) is inverted or degenerate", "Jacobian determinant"]);
}

#[test]
fn unknown_set_name() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*NSET, NSET=BASE\n1, 2, 3\n*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n{MAT}*SOLID SECTION, ELSET=E, MATERIAL=STEEL\n"));
    let (code, _, err) = flexcut(&["modes", p.to_str().unwrap(), "--fix", "BOTTOM"]);
    assert_ne!(code, 0);
    assert!(err.contains("unknown node set 'BOTTOM'") && err.contains("BASE"), "{err}");
    // and inside the deck: *BOUNDARY on an unknown set names file and line
    let p2 = deck(dir.path(), "e.inp", &format!("{NODES}*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n{MAT}*SOLID SECTION, ELSET=E, MATERIAL=STEEL\n*BOUNDARY\nBOTTOM, 1, 3\n"));
    expect_error(&p2, &["e.inp:16", "node set 'BOTTOM' is not defined"]);
}

#[test]
fn non_numeric_field_with_line_number() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1.x, 0\n");
    expect_error(&p, &["d.inp:4", "field 3 is not a number: '1.x'"]);
}

#[test]
fn truncated_binary_msh() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gmsh/plate_hole_tet10_bin.msh");
    let bytes = std::fs::read(src).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cut.msh");
    std::fs::write(&p, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (code, _, err) = flexcut(&["modes", p.to_str().unwrap(), "--material", "steel"]);
    assert_ne!(code, 0);
    assert!(err.contains("cut.msh") && err.contains("truncated binary data") && err.contains("byte offset"), "{err}");
}

#[test]
fn old_msh_version_is_refused_with_advice() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "old.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n");
    let (code, _, err) = flexcut(&["modes", p.to_str().unwrap(), "--material", "steel"]);
    assert_ne!(code, 0);
    assert!(err.contains("old.msh:2") && err.contains("version 2.2 is not supported") && err.contains("4.1"), "{err}");
}

#[test]
fn gmsh_without_material_asks_for_one() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gmsh/beam_hex20.msh");
    let (code, _, err) = flexcut(&["modes", src.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("no material") && err.contains("--material"), "{err}");
}

#[test]
fn bad_interface_specifications() {
    let dir = tempfile::tempdir().unwrap();
    let p = deck(dir.path(), "d.inp", &format!("{NODES}*NSET, NSET=A\n1, 2, 3\n*ELEMENT, TYPE=C3D4, ELSET=E\n1, 1, 2, 3, 4\n{MAT}*SOLID SECTION, ELSET=E, MATERIAL=STEEL\n"));
    let out = dir.path().join("b.fxb");
    let (code, _, err) = flexcut(&["reduce", p.to_str().unwrap(), "--interface", "A:weld", "-o", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("weld") && err.contains("rbe2, rbe3 or node"), "{err}");
    let (code, _, err) = flexcut(&["reduce", p.to_str().unwrap(), "--interface", "A:rbe2@1,2", "-o", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("three coordinates"), "{err}");
    let (code, _, err) = flexcut(&["reduce", p.to_str().unwrap(), "--interface", "NOPE", "-o", out.to_str().unwrap()]);
    assert_ne!(code, 0);
    assert!(err.contains("NOPE") && err.contains("unknown node set"), "{err}");
    assert!(!out.exists(), "no output file after a failure");
}

#[test]
fn bad_material_option() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/gmsh/beam_hex20.msh");
    let (code, _, err) = flexcut(&["modes", src.to_str().unwrap(), "--material", "E=2e11,nu=0.7,rho=7850"]);
    assert_ne!(code, 0);
    assert!(err.contains("-1 < nu < 0.5"), "{err}");
}
