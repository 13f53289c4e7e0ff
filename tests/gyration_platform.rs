//! The EBZ75 gyration platform mesh (meshes/gyration_platform, study 002): its mass is the
//! published 740.15 kg, and regenerating it with other rib thicknesses changes the mass by the
//! ribs' volume change (needs the Python gmsh package, which .ci/run installs).

use std::path::Path;
use std::process::Command;

use flexcut_fe::mesh::{Material, Units};
use flexcut_fe::{ReadOptions, read_mesh};

mod common;
use common::{rel, root};

const RHO: f64 = 7850.0;

fn mass(path: &Path) -> f64 {
    // Q235A as flexcut --material q235a gives it (GB 50017-2017 table 4.4.8)
    let q235a = Material::new("q235a", 206e9, 0.3, RHO);
    let mesh = read_mesh(path, &ReadOptions { units: Units::SI, default_material: Some(q235a) }).unwrap();
    flexcut_fe::massprops::mass_properties(&mesh).unwrap().mass
}

/// Study 002: "the mass of the gyration platform is 740.15 kg" (749.18 kg after the
/// optimisation added 9.03 kg). The issue asks for 2 %; the script calibrates the base plate
/// thickness to the published mass, so the mesh (straight-sided approximations of the holes)
/// comes within 0.05 %.
#[test]
fn platform_mesh_weighs_what_study_002_publishes() {
    let m = mass(&root().join("meshes/gyration_platform/platform.msh"));
    assert!(rel(m, 740.15) < 5e-4, "{m} kg");
}

fn gmsh_available() -> bool {
    Command::new("python3").args(["-c", "import gmsh"]).output().map(|o| o.status.success()).unwrap_or(false)
}

/// P10 (outer ribs), P2 (inner ribs), P5 (upper ear connecting plate) from 27.5 to 30 mm, one
/// at a time: the mass grows by rho x dP x the plates' area normal to their thickness:
/// P10: 2 ribs of 1.0 x 0.30 m plus the P5 plate's width (0.30 m x P5 = 27.5 mm);
/// P2: 2 ribs of 1.0 x 0.30 m; P5: 0.30 x (0.80 + P10) m less the two ear plates passing
/// through it (0.20 x 0.05 m each).
#[test]
fn changing_the_rib_thicknesses_changes_the_mass_accordingly() {
    if !gmsh_available() {
        eprintln!("note: python3 -c 'import gmsh' failed: the regeneration test is skipped (pip install gmsh)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let script = root().join("meshes/gyration_platform/make.py");
    let regenerate = |args: &[&str], name: &str| -> f64 {
        let out = dir.path().join(name);
        let o = Command::new("python3").arg(&script).args(args).args(["--size", "0.08", "--out", out.to_str().unwrap()]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        mass(&out)
    };
    let base = regenerate(&[], "nominal.msh");
    let dp = 0.0025;
    let cases = [("--p10", 2.0 * 1.0 * 0.30 + 0.30 * 0.0275), ("--p2", 2.0 * 1.0 * 0.30), ("--p5", 0.30 * (0.80 + 0.0275) - 2.0 * 0.20 * 0.05)];
    for (flag, area) in cases {
        let m = regenerate(&[flag, "0.030"], &format!("{}.msh", &flag[2..]));
        let want = RHO * dp * area;
        assert!(rel(m - base, want) < 0.01, "{flag}: mass change {} kg, expected {want} kg", m - base);
    }
}
