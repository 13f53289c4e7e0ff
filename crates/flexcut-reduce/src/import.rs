//! Stiffness and mass matrices exported by other FE codes, reduced through the same
//! Craig–Bampton path as flexcut's own assembly.
//!
//! Formats:
//! - CalculiX matrix storage (`*FREQUENCY, SOLVER=MATRIXSTORAGE`): `job.sti`, `job.mas`
//!   ("row col value", 1-based, upper triangle) and `job.dof` ("node.direction" per row); the
//!   deck's *BOUNDARY DOFs are already removed.
//! - Abaqus `*MATRIX OUTPUT, FORMAT=MATRIX INPUT` (`job_STIF2.mtx`, `job_MASS2.mtx`):
//!   "row node, row dof, column node, column dof, value", any triangle; or
//!   `FORMAT=COORDINATE`: "row, column, value" with Abaqus's equation numbers, which the file
//!   does not map to nodes: read as d DOFs per node (d = 3 or 6, from the matrix size over the
//!   coordinates file's nodes) in ascending node id, the numbering of a part whose nodes all
//!   carry the same DOFs (Exudyn's `FEMinterface.ReadStiffnessMatrixFromAbaqus` reads it the
//!   same way), and refused unless the stiffness then leaves the six rigid motions free.
//! - MatrixMarket `.mtx` (e.g. ANSYS `*SMAT` + `*EXPORT,...,MMF`) read with sprs, plus a DOF map
//!   (ANSYS `.mapping`: "equation node label" with labels UX..ROTZ or 1..6; or CalculiX style
//!   "node.direction" lines).
//! - Nastran DMIG punch (`.pch`), small, large (DMIG*) or free field, IFO 6 (symmetric) or 1
//!   (square), real.
//!
//! Geometry (node coordinates, and optionally elements and sets for stress recovery and the
//! surface) comes from a companion mesh file, usually the deck that produced the matrices.
//!
//! Units: the matrices are in the file's consistent unit system; with length unit L, force unit
//! F and mass unit m_u, K_SI = F L D^-1 K D^-1 and M_SI = m_u L^2 D^-1 M D^-1 with
//! D = diag(L for translations, 1 for rotations) (energy is invariant).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use flexcut_fe::mesh::{Mesh, Units};
use flexcut_fe::sparse::{self, SymCsc};
use flexcut_fe::{ReadOptions, read_mesh};
use serde::Deserialize;
use sha2::{Digest, Sha256};

use crate::error::{ReduceError, Result};

/// The import description (a small TOML file next to the matrices).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportSpec {
    /// "calculix", "abaqus", "matrix-market" or "nastran-dmig"
    pub format: String,
    /// the stiffness matrix file
    pub stiffness: PathBuf,
    /// the mass matrix file
    pub mass: PathBuf,
    /// DOF map (calculix .dof, ANSYS .mapping); required for calculix and matrix-market
    pub dof_map: Option<PathBuf>,
    /// mesh file with the node coordinates (and optionally elements and sets)
    pub coordinates: PathBuf,
    /// unit system of the matrices and the mesh: "si" (default) or "mm-t-s"
    pub units: Option<String>,
    /// Nastran: matrix names (default: KAAX / MAAX, or the first DMIG names starting with K / M)
    pub stiffness_name: Option<String>,
    /// Nastran: the mass matrix's name
    pub mass_name: Option<String>,
    /// keep the elements of the coordinates mesh for stress recovery and the surface (default true)
    pub use_elements: Option<bool>,
}

/// An imported system ready for modes or reduction.
pub struct Imported {
    /// the node coordinates (and elements, when kept)
    pub mesh: Mesh,
    /// (node index, component 0..6) of every matrix row
    pub dofs: Vec<(usize, u8)>,
    /// the stiffness matrix
    pub k: SymCsc,
    /// the mass matrix
    pub m: SymCsc,
    /// SHA-256 over the matrix, DOF map and coordinate files
    pub hash: String,
    /// the format, as recorded in a super-element's source
    pub kind: String,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> ReduceError + '_ {
    move |e| ReduceError::Io { path: path.to_path_buf(), err: e }
}

fn err(path: &Path, line: usize, msg: impl Into<String>) -> ReduceError {
    ReduceError::Import { path: path.to_path_buf(), line, msg: msg.into() }
}

/// Reads an import description file and resolves its paths against its directory.
pub fn read_spec(path: &Path) -> Result<ImportSpec> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut spec: ImportSpec = toml::from_str(&text).map_err(|e| err(path, 0, format!("invalid import description: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let fix = |p: &PathBuf| if p.is_absolute() { p.clone() } else { dir.join(p) };
    spec.stiffness = fix(&spec.stiffness);
    spec.mass = fix(&spec.mass);
    spec.coordinates = fix(&spec.coordinates);
    spec.dof_map = spec.dof_map.as_ref().map(fix);
    Ok(spec)
}

/// The import description implied by a CalculiX `job.sti` (siblings job.mas, job.dof, job.inp).
pub fn calculix_spec(sti: &Path) -> ImportSpec {
    ImportSpec {
        format: "calculix".into(),
        stiffness: sti.to_path_buf(),
        mass: sti.with_extension("mas"),
        dof_map: Some(sti.with_extension("dof")),
        coordinates: sti.with_extension("inp"),
        units: None,
        stiffness_name: None,
        mass_name: None,
        use_elements: None,
    }
}

/// Parses "node.direction" (CalculiX) or "eqn node label" (ANSYS) DOF maps into
/// (node id, component 0..6) per matrix row.
pub fn read_dof_map(path: &Path) -> Result<Vec<(u64, u8)>> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') || t.starts_with('!') || t.starts_with("**") {
            continue;
        }
        let f: Vec<&str> = t.split(|c: char| c.is_whitespace() || c == ',').filter(|s| !s.is_empty()).collect();
        if f.len() == 1 && f[0].contains('.') {
            let (n, d) = f[0].split_once('.').unwrap();
            let node = n.parse::<u64>().map_err(|_| err(path, i + 1, format!("'{}' is not node.direction", f[0])))?;
            let dir = d.parse::<u8>().map_err(|_| err(path, i + 1, format!("'{}' is not node.direction", f[0])))?;
            if !(1..=6).contains(&dir) {
                return Err(err(path, i + 1, format!("direction {dir} is not 1..6 (temperature or other DOFs are not supported)")));
            }
            out.push((node, dir - 1));
        } else if f.len() >= 3 {
            let Ok(eq) = f[0].parse::<usize>() else {
                continue; // header line ("Matrix Eqn Node DOF")
            };
            let node = f[1].parse::<u64>().map_err(|_| err(path, i + 1, format!("node '{}' is not an integer", f[1])))?;
            let comp = match f[2].to_ascii_uppercase().as_str() {
                "UX" | "1" => 0,
                "UY" | "2" => 1,
                "UZ" | "3" => 2,
                "ROTX" | "4" => 3,
                "ROTY" | "5" => 4,
                "ROTZ" | "6" => 5,
                other => return Err(err(path, i + 1, format!("DOF label '{other}' is not UX, UY, UZ, ROTX, ROTY, ROTZ or 1..6"))),
            };
            if eq != out.len() + 1 {
                return Err(err(path, i + 1, format!("equation {eq} out of order (expected {})", out.len() + 1)));
            }
            out.push((node, comp));
        } else {
            return Err(err(path, i + 1, format!("cannot read DOF map line '{t}'")));
        }
    }
    Ok(out)
}

/// Triplets (row, col, value) 0-based, any triangle, from "row col value" text (CalculiX;
/// Abaqus COORDINATE, commas allowed and `*` lines skipped).
fn read_rcv(path: &Path) -> Result<Vec<(usize, usize, f64)>> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).collect();
        if f.is_empty() || f[0].starts_with('*') {
            continue;
        }
        if f.len() != 3 {
            return Err(err(path, i + 1, format!("expected 'row column value', found {} fields", f.len())));
        }
        let r = f[0].parse::<usize>().map_err(|_| err(path, i + 1, format!("row '{}' is not an integer", f[0])))?;
        let c = f[1].parse::<usize>().map_err(|_| err(path, i + 1, format!("column '{}' is not an integer", f[1])))?;
        let v = parse_real(f[2]).ok_or_else(|| err(path, i + 1, format!("value '{}' is not a number", f[2])))?;
        if r == 0 || c == 0 {
            return Err(err(path, i + 1, "indices are 1-based"));
        }
        out.push((r - 1, c - 1, v));
    }
    Ok(out)
}

/// Fortran and Nastran reals: 1.0D+03, 1.0E3, 1.2345+06, -1.2-3.
pub fn parse_real(s: &str) -> Option<f64> {
    let t = s.trim().replace(['D', 'd'], "E");
    if let Ok(v) = t.parse::<f64>() {
        return Some(v);
    }
    // implicit exponent: sign after the first character without E
    let b = t.as_bytes();
    for k in 1..b.len() {
        if (b[k] == b'+' || b[k] == b'-') && b[k - 1] != b'E' && b[k - 1] != b'e' {
            let fixed = format!("{}E{}", &t[..k], &t[k..]);
            return fixed.parse::<f64>().ok();
        }
    }
    None
}

/// Symmetric matrix from triplets, accepting lower, upper or full storage (a full matrix must
/// be symmetric: mirrored entries are checked and kept once).
fn sym_from_triplets(path: &Path, n: usize, t: &[(usize, usize, f64)]) -> Result<SymCsc> {
    let mut lower: HashMap<(usize, usize), f64> = HashMap::new();
    let mut seen_upper = false;
    let mut seen_lower = false;
    for &(r, c, _) in t {
        if r >= n || c >= n {
            return Err(err(path, 0, format!("entry ({}, {}) outside the {n} DOFs of the DOF map", r + 1, c + 1)));
        }
        if r > c {
            seen_lower = true;
        }
        if r < c {
            seen_upper = true;
        }
    }
    let full = seen_lower && seen_upper;
    for &(r, c, v) in t {
        let key = if r >= c { (r, c) } else { (c, r) };
        if full && r < c {
            continue; // the lower copy is used
        }
        *lower.entry(key).or_insert(0.0) += v;
    }
    if full {
        // check symmetry
        let scale = lower.values().fold(0.0f64, |a, v| a.max(v.abs()));
        for &(r, c, v) in t {
            if r < c {
                let l = lower.get(&(c, r)).copied().unwrap_or(0.0);
                if (l - v).abs() > 1e-9 * scale {
                    return Err(err(path, 0, format!("matrix is not symmetric: ({}, {}) = {v} but ({}, {}) = {l}", r + 1, c + 1, c + 1, r + 1)));
                }
            }
        }
    }
    let trip: Vec<(u32, u32, f64)> = lower.into_iter().map(|((r, c), v)| (r as u32, c as u32, v)).collect();
    Ok(SymCsc::from_lower_triplets(n, &trip))
}

/// Abaqus MATRIX INPUT text: "node, dof, node, dof, value"; returns (triplets by (node,dof)).
fn read_abaqus_matrix(path: &Path) -> Result<Vec<((u64, u8), (u64, u8), f64)>> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('*') {
            continue;
        }
        let f: Vec<&str> = t.split(',').map(|s| s.trim()).collect();
        if f.len() != 5 {
            return Err(err(path, i + 1, format!("expected 'node, dof, node, dof, value' (FORMAT=MATRIX INPUT), found {} fields", f.len())));
        }
        let p = |k: usize| -> Result<u64> { f[k].parse::<u64>().map_err(|_| err(path, i + 1, format!("field {} '{}' is not an integer", k + 1, f[k]))) };
        let (n1, d1, n2, d2) = (p(0)?, p(1)?, p(2)?, p(3)?);
        let v = parse_real(f[4]).ok_or_else(|| err(path, i + 1, format!("value '{}' is not a number", f[4])))?;
        for d in [d1, d2] {
            if !(1..=6).contains(&d) {
                return Err(err(path, i + 1, format!("DOF {d} is not 1..6")));
            }
        }
        out.push(((n1, (d1 - 1) as u8), (n2, (d2 - 1) as u8), v));
    }
    Ok(out)
}

/// Whether an Abaqus matrix file is `FORMAT=COORDINATE` ("row, column, value") rather than
/// `FORMAT=MATRIX INPUT` (five fields): its first data line has three fields.
fn abaqus_is_coordinate(path: &Path) -> Result<bool> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let first = text.lines().map(str::trim).find(|t| !t.is_empty() && !t.starts_with('*'));
    Ok(first.is_some_and(|t| t.split(|c: char| c == ',' || c.is_whitespace()).filter(|f| !f.is_empty()).count() == 3))
}

/// The (node id, component) of each equation of an Abaqus COORDINATE matrix: d DOFs per node
/// in ascending node id, d = (largest equation) / (nodes of the coordinates file), 3 or 6.
fn coordinate_keys(path: &Path, coordinates: &Path, mesh: &Mesh, kt: &[(usize, usize, f64)], mt: &[(usize, usize, f64)]) -> Result<Vec<(u64, u8)>> {
    let n_eq = kt.iter().chain(mt).map(|&(r, c, _)| r.max(c) + 1).max().ok_or_else(|| err(path, 0, "no matrix entries"))?;
    let mut ids = mesh.node_ids.clone();
    ids.sort_unstable();
    let nodes = ids.len();
    let per_node = [3usize, 6].into_iter().find(|d| d * nodes == n_eq).ok_or_else(|| {
        err(
            path,
            0,
            format!(
                "FORMAT=COORDINATE numbers Abaqus's equations without naming their nodes: flexcut reads them as 3 or 6 DOFs per node in ascending node id, which needs {} or {} equations for the {nodes} nodes of {}, but the largest equation is {n_eq}; export with *MATRIX OUTPUT, FORMAT=MATRIX INPUT (node and DOF labels) or give the deck the matrices came from",
                3 * nodes,
                6 * nodes,
                coordinates.display()
            ),
        )
    })?;
    Ok((0..n_eq).map(|e| (ids[e / per_node], (e % per_node) as u8)).collect())
}

/// The stiffness of an unsupported body does no work in a rigid motion: K r = 0, to
/// round-off, for the three unit translations and the three rotations about the centroid. A
/// COORDINATE file read with the wrong DOF map fails it: components mixed up fail the
/// translations, nodes in another order the rotations; so does a matrix with supports in it.
/// `length` is the files' length unit [m] (the rotations' translations in the matrix's units).
fn check_rigid_motions(path: &Path, mesh: &Mesh, dofs: &[(usize, u8)], k: &SymCsc, length: f64) -> Result<()> {
    let n = dofs.len();
    let x: Vec<[f64; 3]> = dofs.iter().map(|&(node, _)| mesh.coords[node].map(|v| v / length)).collect();
    let c = x.iter().fold([0.0; 3], |a, p| [a[0] + p[0] / n as f64, a[1] + p[1] / n as f64, a[2] + p[2] / n as f64]);
    let size = x.iter().fold(0.0f64, |a, p| a.max((0..3).map(|i| (p[i] - c[i]).abs()).fold(0.0, f64::max))).max(f64::MIN_POSITIVE);
    let scale = k.max_abs();
    let per_node = if dofs.iter().any(|&(_, c)| c >= 3) { 6 } else { 3 };
    for mode in 0..6 {
        // translation along `mode`, or rotation about axis `mode - 3` (translations w x r, rotations w)
        let r: Vec<f64> = dofs
            .iter()
            .zip(&x)
            .map(|(&(_, comp), p)| {
                let comp = comp as usize;
                if mode < 3 {
                    return if comp == mode { 1.0 } else { 0.0 };
                }
                let a = mode - 3;
                if comp >= 3 {
                    return if comp - 3 == a { 1.0 } else { 0.0 };
                }
                let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
                // (e_a x d)_comp
                let (j, l) = ((a + 1) % 3, (a + 2) % 3);
                if comp == j {
                    -d[l]
                } else if comp == l {
                    d[j]
                } else {
                    0.0
                }
            })
            .collect();
        let mut y = vec![0.0; n];
        k.matvec(&r, &mut y);
        let worst = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let reach = if mode < 3 { 1.0 } else { size.max(1.0) };
        // a row sums a few dozen entries of size |K|max times |r| <= reach: round-off is 1e-13 of it
        if worst > 1e-8 * scale * reach {
            let row = y.iter().position(|v| v.abs() == worst).unwrap_or(0);
            let what = if mode < 3 { format!("a rigid translation along {}", ["x", "y", "z"][mode]) } else { format!("a rigid rotation about {}", ["x", "y", "z"][mode - 3]) };
            return Err(err(
                path,
                0,
                format!(
                    "FORMAT=COORDINATE read as {per_node} DOFs per node in ascending node id gives a stiffness that resists {what} (|K r| = {worst:.3e} at equation {}, against |K|max |r| = {:.3e}): the equations do not follow that numbering, or the matrix holds supports; export with *MATRIX OUTPUT, FORMAT=MATRIX INPUT, which names each row's node and DOF",
                    row + 1,
                    scale * reach
                ),
            ));
        }
    }
    Ok(())
}

/// Cards of a Nastran bulk file: (first field, data fields) with continuations joined.
pub(crate) fn nastran_cards(path: &Path) -> Result<Vec<(String, Vec<String>, usize)>> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut cards: Vec<(String, Vec<String>, usize)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_end();
        if line.trim().is_empty() || line.starts_with('$') {
            continue;
        }
        let (name, fields) = if line.contains(',') {
            let f: Vec<String> = line.split(',').map(|s| s.trim().to_string()).collect();
            (f[0].clone(), f[1..].to_vec())
        } else {
            let head: String = line.chars().take(8).collect();
            let rest: String = line.chars().skip(8).collect();
            let large = head.trim_end().ends_with('*');
            let w = if large { 16 } else { 8 };
            let n = if large { 4 } else { 8 };
            let chars: Vec<char> = rest.chars().collect();
            let f: Vec<String> = (0..n).map(|k| chars.iter().skip(k * w).take(w).collect::<String>().trim().to_string()).collect();
            (head.trim().to_string(), f)
        };
        let is_cont = name.is_empty() || name.starts_with('*') || name.starts_with('+');
        if is_cont {
            match cards.last_mut() {
                Some(c) => c.1.extend(fields),
                None => return Err(err(path, i + 1, "continuation line before the first card")),
            }
        } else {
            cards.push((name.trim_end_matches('*').to_ascii_uppercase(), fields, i + 1));
        }
    }
    Ok(cards)
}

/// Checks a MatrixMarket coordinate file before sprs reads it (sprs panics on an index outside
/// the declared shape and sizes buffers from the declared count): the size line, every entry's
/// indices in range and its value a finite number, exactly as many entries as declared, and at most
/// `max_dense` rows x columns.
pub(crate) fn validate_matrix_market(path: &Path, max_dense: usize) -> Result<()> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.starts_with('%') && !l.trim().is_empty());
    let Some((i, line)) = lines.next() else { return Err(err(path, 0, "MatrixMarket: no size line")) };
    let f: Vec<usize> = line.split_whitespace().map(|t| t.parse::<usize>()).collect::<std::result::Result<_, _>>().map_err(|_| err(path, i + 1, format!("MatrixMarket: '{line}': expected 'rows cols entries'")))?;
    let [rows, cols, count] = f[..] else { return Err(err(path, i + 1, format!("MatrixMarket: '{line}': expected 'rows cols entries' (coordinate format)"))) };
    if rows.saturating_mul(cols) > max_dense {
        return Err(err(path, i + 1, format!("MatrixMarket: a {rows} x {cols} matrix is larger than the {max_dense} entries a reduced matrix may hold")));
    }
    let mut seen = 0usize;
    for (i, line) in lines {
        let t: Vec<&str> = line.split_whitespace().collect();
        let idx = |k: usize, n: usize, what: &str| -> Result<()> {
            match t.get(k).and_then(|s| s.parse::<usize>().ok()) {
                Some(v) if (1..=n).contains(&v) => Ok(()),
                _ => Err(err(path, i + 1, format!("MatrixMarket: {what} index '{}' is not in 1..{n}", t.get(k).unwrap_or(&"")))),
            }
        };
        idx(0, rows, "row")?;
        idx(1, cols, "column")?;
        if let Some(v) = t.get(2) {
            if !v.parse::<f64>().is_ok_and(f64::is_finite) {
                return Err(err(path, i + 1, format!("MatrixMarket: value '{v}' is not a finite number")));
            }
        }
        seen += 1;
        if seen > count {
            return Err(err(path, i + 1, format!("MatrixMarket: more entries than the {count} the size line declares")));
        }
    }
    if seen != count {
        return Err(err(path, 0, format!("MatrixMarket: {seen} entries, the size line declares {count}")));
    }
    Ok(())
}

/// DMIG matrices by name: (ifo, entries ((node, comp), (node, comp), value)), components 0..6
/// for grid DOFs of a full model (scalar points refused).
fn read_dmig(path: &Path) -> Result<HashMap<String, (i64, Vec<((u64, u8), (u64, u8), f64)>)>> {
    let raw = read_dmig_raw(path)?;
    let mut out = HashMap::new();
    for (name, (ifo, entries, lines)) in raw {
        if ifo == 2 {
            // a rectangular matrix (mode shapes, say) is not a K or an M: leave it out
            continue;
        }
        let mut v = Vec::with_capacity(entries.len());
        for (((gi, ci), (gj, cj), a), line) in entries.into_iter().zip(lines) {
            let comp = |c: u8| -> Result<u8> {
                if (1..=6).contains(&c) { Ok(c - 1) } else { Err(err(path, line, format!("DMIG {name}: component {c} (a scalar point) is not a grid DOF; a reduced super-element with modal coordinates is read by `flexcut import-reduced`"))) }
            };
            v.push(((gi, comp(ci)?), (gj, comp(cj)?), a));
        }
        out.insert(name, (ifo, v));
    }
    Ok(out)
}

/// DMIG entries by matrix name as the punch gives them: (ifo, entries ((point, component),
/// (point, component), value) with component 1..6 for a grid and 0 for a scalar point, the line
/// of each entry).
#[allow(clippy::type_complexity)]
pub(crate) fn read_dmig_raw(path: &Path) -> Result<HashMap<String, (i64, Vec<((u64, u8), (u64, u8), f64)>, Vec<usize>)>> {
    let cards = nastran_cards(path)?;
    #[allow(clippy::type_complexity)]
    let mut out: HashMap<String, (i64, Vec<((u64, u8), (u64, u8), f64)>, Vec<usize>)> = HashMap::new();
    for (name, f, line) in cards {
        if name != "DMIG" {
            continue;
        }
        let g = |k: usize| f.get(k).map(|s| s.as_str()).unwrap_or("");
        let mname = g(0).to_string();
        if g(1) == "0" {
            let ifo: i64 = g(2).parse().map_err(|_| err(path, line, format!("DMIG {mname}: IFO '{}' is not an integer", g(2))))?;
            let tin: i64 = g(3).parse().unwrap_or(2);
            if tin > 2 {
                return Err(err(path, line, format!("DMIG {mname}: complex matrices (TIN={tin}) are not supported")));
            }
            if ifo != 6 && ifo != 1 && ifo != 2 {
                return Err(err(path, line, format!("DMIG {mname}: IFO={ifo}; expected symmetric (6), square (1) or rectangular (2)")));
            }
            out.entry(mname).or_insert((ifo, Vec::new(), Vec::new())).0 = ifo;
            continue;
        }
        let component = |s: &str| -> Result<u8> {
            // a scalar point's component is 0 or blank
            let c: u8 = if s.is_empty() { 0 } else { s.parse().map_err(|_| err(path, line, format!("DMIG {mname}: component '{s}' is not an integer")))? };
            if c > 6 {
                return Err(err(path, line, format!("DMIG {mname}: component {c}; expected 1..6 (grid) or 0 (scalar point)")));
            }
            Ok(c)
        };
        let gj: u64 = g(1).parse().map_err(|_| err(path, line, format!("DMIG {mname}: column grid '{}' is not an integer", g(1))))?;
        let cj = component(g(2))?;
        let entry = out.entry(mname.clone()).or_insert((6, Vec::new(), Vec::new()));
        let mut k = 4;
        while k + 2 < f.len() + 1 {
            let gi = g(k);
            if gi.is_empty() {
                break;
            }
            let gi: u64 = gi.parse().map_err(|_| err(path, line, format!("DMIG {mname}: row grid '{gi}' is not an integer")))?;
            let ci = component(g(k + 1))?;
            let a = parse_real(g(k + 2)).ok_or_else(|| err(path, line, format!("DMIG {mname}: value '{}' is not a number", g(k + 2))))?;
            entry.1.push(((gi, ci), (gj, cj), a));
            entry.2.push(line);
            k += 4;
        }
    }
    Ok(out)
}

/// Builds a system from (node, comp) keyed entries: DOFs numbered in order of (node id, comp).
fn keyed(path_k: &Path, k: &[((u64, u8), (u64, u8), f64)], m: &[((u64, u8), (u64, u8), f64)]) -> Result<(Vec<(u64, u8)>, Vec<(usize, usize, f64)>, Vec<(usize, usize, f64)>)> {
    let mut keys: Vec<(u64, u8)> = k.iter().chain(m).flat_map(|(a, b, _)| [*a, *b]).collect();
    keys.sort_unstable();
    keys.dedup();
    let idx: HashMap<(u64, u8), usize> = keys.iter().enumerate().map(|(i, k)| (*k, i)).collect();
    let conv = |v: &[((u64, u8), (u64, u8), f64)]| v.iter().map(|(a, b, x)| (idx[a], idx[b], *x)).collect::<Vec<_>>();
    if keys.is_empty() {
        return Err(err(path_k, 0, "no matrix entries"));
    }
    Ok((keys, conv(k), conv(m)))
}

/// Reads an imported system.
pub fn import(spec: &ImportSpec) -> Result<Imported> {
    let units = match &spec.units {
        Some(u) => Units::parse(u)?,
        None => Units::SI,
    };
    let mut hasher = Sha256::new();
    let mut files = vec![spec.stiffness.clone(), spec.mass.clone(), spec.coordinates.clone()];
    if let Some(d) = &spec.dof_map {
        files.push(d.clone());
    }
    for f in &files {
        hasher.update(std::fs::read(f).map_err(io(f))?);
    }
    let mut mesh = read_mesh(&spec.coordinates, &ReadOptions { units, default_material: None })?;
    if !spec.use_elements.unwrap_or(true) {
        mesh.elements.clear();
        mesh.element_sets.clear();
    }
    let fmt = spec.format.to_ascii_lowercase();
    let (keys, kt, mt) = match fmt.as_str() {
        "calculix" | "matrix-market" => {
            let map_path = spec.dof_map.as_ref().ok_or_else(|| err(&spec.stiffness, 0, format!("format {fmt} needs dof_map")))?;
            let keys = read_dof_map(map_path)?;
            let (kt, mt) = if fmt == "calculix" {
                (read_rcv(&spec.stiffness)?, read_rcv(&spec.mass)?)
            } else {
                let rd = |p: &Path| -> Result<Vec<(usize, usize, f64)>> {
                    validate_matrix_market(p, usize::MAX)?;
                    let tri: sprs::TriMat<f64> = sprs::io::read_matrix_market(p).map_err(|e| err(p, 0, format!("MatrixMarket: {e}")))?;
                    Ok(tri.triplet_iter().map(|(v, (r, c))| (r, c, *v)).collect())
                };
                (rd(&spec.stiffness)?, rd(&spec.mass)?)
            };
            (keys, kt, mt)
        }
        "abaqus" if abaqus_is_coordinate(&spec.stiffness)? => {
            let (kt, mt) = (read_rcv(&spec.stiffness)?, read_rcv(&spec.mass)?);
            let keys = coordinate_keys(&spec.stiffness, &spec.coordinates, &mesh, &kt, &mt)?;
            (keys, kt, mt)
        }
        "abaqus" => {
            let k = read_abaqus_matrix(&spec.stiffness)?;
            let m = read_abaqus_matrix(&spec.mass)?;
            keyed(&spec.stiffness, &k, &m)?
        }
        "nastran-dmig" | "nastran" | "dmig" => {
            let mut all = read_dmig(&spec.stiffness)?;
            if spec.mass != spec.stiffness {
                all.extend(read_dmig(&spec.mass)?);
            }
            let pick = |want: &Option<String>, default: &str, prefix: char| -> Result<Vec<((u64, u8), (u64, u8), f64)>> {
                let name = match want {
                    Some(n) => n.to_ascii_uppercase(),
                    None if all.contains_key(default) => default.to_string(),
                    None => {
                        let mut names: Vec<&String> = all.keys().filter(|k| k.starts_with(prefix)).collect();
                        names.sort();
                        names.first().map(|s| s.to_string()).ok_or_else(|| err(&spec.stiffness, 0, format!("no DMIG matrix named {default} or starting with {prefix}")))?
                    }
                };
                let (ifo, v) = all.get(&name).ok_or_else(|| err(&spec.stiffness, 0, format!("no DMIG matrix named {name}")))?;
                let _ = ifo;
                Ok(v.clone())
            };
            let k = pick(&spec.stiffness_name, "KAAX", 'K')?;
            let m = pick(&spec.mass_name, "MAAX", 'M')?;
            keyed(&spec.stiffness, &k, &m)?
        }
        other => return Err(ReduceError::Input(format!("import format '{other}' is not one of calculix, abaqus, matrix-market, nastran-dmig"))),
    };
    let n = keys.len();
    let mut dofs = Vec::with_capacity(n);
    for (i, &(id, c)) in keys.iter().enumerate() {
        let node = *mesh.node_index.get(&id).ok_or_else(|| err(spec.dof_map.as_deref().unwrap_or(&spec.stiffness), i + 1, format!("node {id} of the matrices has no coordinates in {}", spec.coordinates.display())))?;
        dofs.push((node, c));
    }
    let k = sym_from_triplets(&spec.stiffness, n, &kt)?;
    let m = sym_from_triplets(&spec.mass, n, &mt)?;
    if fmt == "abaqus" && abaqus_is_coordinate(&spec.stiffness)? {
        check_rigid_motions(&spec.stiffness, &mesh, &dofs, &k, units.length)?;
    }
    let (mut k, mut m) = sparse::union(&k, &m);
    // units
    let lu = units.length;
    let force = units.stress * lu * lu;
    let dscale: Vec<f64> = dofs.iter().map(|&(_, c)| if c < 3 { 1.0 / lu } else { 1.0 }).collect();
    let p = k.pattern.clone();
    for j in 0..n {
        for q in p.col_ptr[j] as usize..p.col_ptr[j + 1] as usize {
            let i = p.row_idx[q] as usize;
            let s = dscale[i] * dscale[j];
            k.values[q] *= force * lu * s;
            m.values[q] *= units.mass * lu * lu * s;
        }
    }
    Ok(Imported { mesh, dofs, k, m, hash: format!("{:x}", hasher.finalize()), kind: fmt })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nastran_reals() {
        assert_eq!(parse_real("1.5D+03"), Some(1500.0));
        assert_eq!(parse_real("1.2345+06"), Some(1.2345e6));
        assert_eq!(parse_real("-1.2-3"), Some(-1.2e-3));
        assert_eq!(parse_real("7."), Some(7.0));
        assert_eq!(parse_real("abc"), None);
    }
}
