//! flexcut-fe: the finite-element core of flexcut.
//!
//! Files -> [`Mesh`] (readers for Abaqus `.inp` and Gmsh `.msh` 4.1) -> [`DofSystem`] (DOF
//! numbering with fixed DOFs and RBE2/RBE3 interface couplings eliminated) -> [`Assembled`]
//! (sparse K and M on the independent DOFs). Units are SI throughout: m, kg, s, N, Pa.
//!
//! Elements: Tet4, Tet10, Hex8, Hex8I (incompatible modes), Hex20, Hex20R, 2-node Timoshenko
//! beam (B31), point mass and rotary inertia; consistent or lumped mass.

pub mod abaqus;
pub mod assemble;
pub mod beam;
pub mod dofs;
pub mod error;
pub mod generate;
pub mod gmsh;
pub mod massprops;
pub mod mem;
pub mod mesh;
pub mod quadrature;
pub mod quality;
pub mod recover;
pub mod solid;
pub mod sparse;

use std::io::Write;
use std::path::Path;

pub use assemble::{Assembled, AssemblyOptions, AssemblyStats, assemble};
pub use dofs::{Coupling, DofMap, DofSystem, InterfaceDef, InterfaceSpec, RefPoint};
pub use error::{Diagnostic, FeError, Location, Result, Severity};
pub use mesh::{BeamProfile, Element, ElementKind, FixedDof, Material, Mesh, Property, Units};
pub use sparse::{SymCsc, SymPattern};

/// Mesh file formats flexcut reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    Abaqus,
    Gmsh,
}

impl MeshFormat {
    /// By file extension (.inp, .msh).
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).as_deref() {
            Some("inp") => Some(MeshFormat::Abaqus),
            Some("msh") => Some(MeshFormat::Gmsh),
            _ => None,
        }
    }
}

/// Options for reading a mesh.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    pub units: Units,
    /// Material for solid elements without one (Gmsh meshes carry none).
    pub default_material: Option<Material>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self { units: Units::SI, default_material: None }
    }
}

/// Reads a mesh file, picking the reader by extension, and assigns the default material.
pub fn read_mesh(path: &Path, opts: &ReadOptions) -> Result<Mesh> {
    if !path.exists() {
        return Err(FeError::Io { path: path.to_path_buf(), err: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file") });
    }
    let mut mesh = match MeshFormat::from_path(path) {
        Some(MeshFormat::Abaqus) => abaqus::read(path, opts.units)?,
        Some(MeshFormat::Gmsh) => gmsh::read(path, opts.units)?,
        None => {
            return Err(FeError::Parse {
                loc: Location::new(path, 0),
                msg: "unknown mesh format: expected an Abaqus deck (.inp) or a Gmsh mesh (.msh)".into(),
            });
        }
    };
    if let Some(m) = &opts.default_material {
        mesh.assign_default_solid_material(m.clone());
    }
    Ok(mesh)
}

/// Writes a file atomically: to a temporary name in the same directory, then renames it, so a
/// reader never sees a half-written file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| "out".into());
    remove_stale_temporaries(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let io = |e| FeError::Write { path: path.to_path_buf(), err: e };
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    // on every failure (a full disk, a rename across devices) the temporary goes too
    written.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(e)
    })
}

/// Removes `.<name>.tmp<pid>` files in `dir` left by a `write_atomic` whose process no longer
/// runs (killed mid-write: a SIGKILL leaves no chance to clean up, so the next writer does).
fn remove_stale_temporaries(dir: &Path, name: &str) {
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().to_string();
        let Some(pid) = file.strip_prefix(&prefix).and_then(|p| p.parse::<i32>().ok()) else { continue };
        if pid != std::process::id() as i32 && !process_alive(pid) {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Whether process `pid` exists (signal 0 probes without sending anything).
fn process_alive(pid: i32) -> bool {
    // SAFETY: kill with signal 0 performs only the existence and permission check
    let r = unsafe { libc::kill(pid, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

#[cfg(test)]
mod atomic_tests {
    /// A SIGKILL during a write left `.platform.fxb.tmpNNN` (90 MB) behind for good.
    #[test]
    fn write_atomic_removes_temporaries_of_dead_writers_and_its_own_on_failure() {
        let dir = tempfile::tempdir().unwrap();
        // a pid far above pid_max: no such process
        let stale = dir.path().join(".out.bin.tmp2147483000");
        std::fs::write(&stale, b"half").unwrap();
        let target = dir.path().join("out.bin");
        super::write_atomic(&target, b"whole").unwrap();
        assert!(!stale.exists(), "the dead writer's temporary is removed");
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        // a target that is a directory: the rename fails, and no temporary is left
        let blocked = dir.path().join("sub");
        std::fs::create_dir(&blocked).unwrap();
        std::fs::write(blocked.join("x"), b"x").unwrap();
        assert!(super::write_atomic(&blocked, b"data").is_err());
        let left: Vec<String> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name().to_string_lossy().to_string()).filter(|n| n.contains(".tmp")).collect();
        assert!(left.is_empty(), "{left:?}");
    }
}
