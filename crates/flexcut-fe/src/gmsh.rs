//! Gmsh MSH 4.1 reader, ASCII and binary (little-endian, 8-byte size_t).
//!
//! Physical groups become named sets: a physical group of dimension 3 gives an element set of
//! its solid elements and a node set; lower-dimensional groups (surfaces of bolt holes, edges,
//! points) give node sets. Elements of dimension < 3 are not assembled. Node order is converted
//! to Abaqus's (Tet10: Gmsh nodes 8 and 9 swap; Hex20: mid-side nodes reordered).
//! Format reference: Gmsh reference manual, section "MSH file format" (version 4.1).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

use crate::error::{Diagnostic, FeError, Location, Result, Severity};
use crate::mesh::{Element, ElementKind, Mesh, Property, Units};

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    path: PathBuf,
    binary: bool,
}

impl<'a> Cursor<'a> {
    /// Line of a byte position (counted only when an error needs it: O(file size)).
    fn line_at(&self, pos: usize) -> usize {
        1 + self.data[..pos.min(self.data.len())].iter().filter(|&&b| b == b'\n').count()
    }
    fn loc_at(&self, pos: usize) -> Location {
        if self.binary { Location::new(&self.path, 0) } else { Location::new(&self.path, self.line_at(pos)) }
    }
    fn loc(&self) -> Location {
        self.loc_at(self.pos)
    }
    fn skip_ws(&mut self) {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }
    fn token(&mut self, what: &str) -> Result<&'a str> {
        self.skip_ws();
        let s = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if s == self.pos {
            return Err(FeError::Parse { loc: self.loc(), msg: format!("unexpected end of file while reading {what}") });
        }
        std::str::from_utf8(&self.data[s..self.pos]).map_err(|_| FeError::Parse { loc: self.loc(), msg: format!("non-text bytes while reading {what}") })
    }
    fn line(&mut self) -> Result<&'a str> {
        let s = self.pos;
        while self.pos < self.data.len() && self.data[self.pos] != b'\n' {
            self.pos += 1;
        }
        let l = &self.data[s..self.pos];
        if self.pos < self.data.len() {
            self.pos += 1;
        }
        Ok(std::str::from_utf8(l).unwrap_or("").trim_end_matches('\r'))
    }
    fn ascii_num<T: std::str::FromStr>(&mut self, what: &'static str) -> Result<T> {
        let t = self.token(what)?;
        let end = self.pos;
        t.parse::<T>().map_err(|_| FeError::NonNumeric { loc: Location::new(&self.path, self.line_at(end)), field: 0, text: t.to_string(), expected: what })
    }
    fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.pos + n > self.data.len() {
            return Err(FeError::Truncated { path: self.path.clone(), what: what.to_string(), offset: self.pos, needed: n, available: self.data.len() });
        }
        let b = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(b)
    }
    /// C `int`
    fn int(&mut self, what: &'static str) -> Result<i64> {
        if self.binary {
            let b = self.bytes(4, what)?;
            Ok(i32::from_le_bytes(b.try_into().unwrap()) as i64)
        } else {
            self.ascii_num::<i64>(what)
        }
    }
    /// C `size_t`
    fn size(&mut self, what: &'static str) -> Result<u64> {
        if self.binary {
            let b = self.bytes(8, what)?;
            Ok(u64::from_le_bytes(b.try_into().unwrap()))
        } else {
            self.ascii_num::<u64>(what)
        }
    }
    fn double(&mut self, what: &'static str) -> Result<f64> {
        let start = self.pos;
        let v = if self.binary {
            let b = self.bytes(8, what)?;
            f64::from_le_bytes(b.try_into().unwrap())
        } else {
            self.ascii_num::<f64>(what)?
        };
        // NaN and inf parse (and come in binary files); no mesh coordinate may be one
        if !v.is_finite() {
            return Err(FeError::NonNumeric { loc: Location::new(&self.path, self.line_at(start)), field: 0, text: v.to_string(), expected: "a finite number" });
        }
        Ok(v)
    }
    fn expect_end(&mut self, name: &str) -> Result<()> {
        self.skip_ws();
        let loc = self.loc();
        let t = self.line()?;
        if t.trim() != format!("$End{name}") {
            return Err(FeError::Parse { loc, msg: format!("expected $End{name}, found '{}'", t.chars().take(40).collect::<String>()) });
        }
        Ok(())
    }
    /// Count guard: a count read from the file must fit in the remaining bytes (binary) or be
    /// plausible, so that a corrupt count is an error, not a huge allocation.
    fn check_count(&self, n: u64, min_bytes_each: usize, what: &str) -> Result<usize> {
        let remaining = self.data.len().saturating_sub(self.pos);
        let need = (n as u128) * (min_bytes_each as u128);
        if need > remaining as u128 {
            return Err(FeError::Truncated { path: self.path.clone(), what: format!("{n} {what}"), offset: self.pos, needed: need.min(usize::MAX as u128) as usize, available: self.data.len() });
        }
        Ok(n as usize)
    }
}

/// Gmsh element type -> (kind for solids, number of nodes, dimension).
fn gmsh_type(t: i64) -> Option<(Option<ElementKind>, usize, usize)> {
    Some(match t {
        4 => (Some(ElementKind::Tet4), 4, 3),
        11 => (Some(ElementKind::Tet10), 10, 3),
        5 => (Some(ElementKind::Hex8), 8, 3),
        17 => (Some(ElementKind::Hex20), 20, 3),
        1 => (None, 2, 1),
        8 => (None, 3, 1),
        2 => (None, 3, 2),
        9 => (None, 6, 2),
        3 => (None, 4, 2),
        16 => (None, 8, 2),
        10 => (None, 9, 2),
        15 => (None, 1, 0),
        _ => return None,
    })
}

/// Reorders Gmsh node lists to Abaqus order.
fn to_abaqus_order(kind: ElementKind, nodes: &mut Vec<usize>) {
    match kind {
        ElementKind::Tet10 => nodes.swap(8, 9),
        ElementKind::Hex20 => {
            const G: [usize; 12] = [8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15];
            let old = nodes.clone();
            for (k, &g) in G.iter().enumerate() {
                nodes[8 + k] = old[g];
            }
        }
        _ => {}
    }
}

/// Reads a Gmsh MSH 4.1 file. Coordinates are multiplied by `units.length`. Solid elements get
/// no material: assign one with `Mesh::assign_default_solid_material`.
pub(crate) fn read(path: &Path, units: Units) -> Result<Mesh> {
    let data = std::fs::read(path).map_err(|e| FeError::Io { path: path.to_path_buf(), err: e })?;
    let mut r = Reader { mesh: Mesh { source: path.to_path_buf(), ..Default::default() }, length: units.length, ..Default::default() };
    r.mesh.hash = format!("{:x}", Sha256::digest(&data));
    let mut c = Cursor { data: &data, pos: 0, path: path.to_path_buf(), binary: false };
    let mut seen_format = false;
    loop {
        c.skip_ws();
        if c.pos >= data.len() {
            break;
        }
        let loc = c.loc();
        let header = c.line()?.trim().to_string();
        if !header.starts_with('$') {
            return Err(FeError::Parse { loc, msg: format!("expected a section header ($MeshFormat, $Nodes, ...), found '{}'", header.chars().take(40).collect::<String>()) });
        }
        match &header[1..] {
            "MeshFormat" => {
                mesh_format(&mut c)?;
                seen_format = true;
            }
            "PhysicalNames" => r.physical_names(&mut c)?,
            "Entities" => r.entities(&mut c)?,
            "Nodes" => r.nodes(&mut c)?,
            "Elements" => r.elements(&mut c)?,
            other => r.skip_section(&mut c, other, loc)?,
        }
    }
    if !seen_format {
        return Err(FeError::Parse { loc: Location::new(path, 1), msg: "not a Gmsh MSH file: no $MeshFormat section".into() });
    }
    Ok(r.finish(path))
}

/// `$MeshFormat`: version 4.1, 8-byte data; a binary file switches the cursor to binary.
fn mesh_format(c: &mut Cursor<'_>) -> Result<()> {
    c.binary = false;
    let vloc = c.loc();
    let version = c.token("version")?.to_string();
    let ft: i64 = c.ascii_num("file type")?;
    let ds: i64 = c.ascii_num("data size")?;
    if !version.starts_with("4.1") {
        return Err(FeError::Parse { loc: vloc, msg: format!("MSH version {version} is not supported: save the mesh as version 4.1 (gmsh -format msh41, or Mesh.MshFileVersion = 4.1)") });
    }
    if ds != 8 {
        return Err(FeError::Parse { loc: vloc, msg: format!("data size {ds} is not supported (expected 8)") });
    }
    if ft == 1 {
        // one int 1 follows after the newline, to detect endianness
        c.line()?;
        c.binary = true;
        let one = c.int("endianness marker")?;
        if one != 1 {
            return Err(FeError::Parse { loc: vloc, msg: "binary file is not little-endian (marker != 1)".into() });
        }
    }
    c.expect_end("MeshFormat")
}

/// What the sections build up: the mesh, and the physical groups its nodes and elements are in.
#[derive(Default)]
struct Reader {
    mesh: Mesh,
    /// metres per file length unit
    length: f64,
    phys_names: HashMap<(i64, i64), String>,
    /// entity (dim, tag) -> physical tags
    entity_phys: HashMap<(i64, i64), Vec<i64>>,
    /// per physical group (dim, tag): node indices and element indices
    group_nodes: BTreeMap<(i64, i64), Vec<usize>>,
    group_elems: BTreeMap<(i64, i64), Vec<usize>>,
    /// elements of dimension < 3, read only for the node sets of their groups
    skipped_lower: usize,
}

impl Reader {
    fn physical_names(&mut self, c: &mut Cursor<'_>) -> Result<()> {
        // always ASCII
        let b = c.binary;
        c.binary = false;
        let n: usize = c.ascii_num("number of physical names")?;
        for _ in 0..n {
            let dim: i64 = c.ascii_num("physical dimension")?;
            let tag: i64 = c.ascii_num("physical tag")?;
            let rest = c.line()?.trim().trim_matches('"').to_string();
            self.phys_names.insert((dim, tag), rest);
        }
        c.binary = b;
        c.expect_end("PhysicalNames")
    }

    fn entities(&mut self, c: &mut Cursor<'_>) -> Result<()> {
        let counts = [c.size("number of points")?, c.size("number of curves")?, c.size("number of surfaces")?, c.size("number of volumes")?];
        for (dim, &n) in counts.iter().enumerate() {
            let n = c.check_count(n, if c.binary { 12 } else { 2 }, "entities")?;
            for _ in 0..n {
                let tag = c.int("entity tag")?;
                let nbox = if dim == 0 { 3 } else { 6 };
                for _ in 0..nbox {
                    c.double("entity bounding box")?;
                }
                let np = c.size("number of physical tags")?;
                let np = c.check_count(np, if c.binary { 4 } else { 1 }, "physical tags")?;
                let mut tags = Vec::with_capacity(np);
                for _ in 0..np {
                    tags.push(c.int("physical tag")?);
                }
                if dim > 0 {
                    let nb = c.size("number of bounding entities")?;
                    let nb = c.check_count(nb, if c.binary { 4 } else { 1 }, "bounding entities")?;
                    for _ in 0..nb {
                        c.int("bounding entity tag")?;
                    }
                }
                self.entity_phys.insert((dim as i64, tag), tags.into_iter().map(|t| t.abs()).collect());
            }
        }
        c.expect_end("Entities")
    }

    fn nodes(&mut self, c: &mut Cursor<'_>) -> Result<()> {
        let nblocks = c.size("number of node blocks")?;
        let _nn = c.size("number of nodes")?;
        c.size("min node tag")?;
        c.size("max node tag")?;
        let nblocks = c.check_count(nblocks, if c.binary { 20 } else { 4 }, "node blocks")?;
        for _ in 0..nblocks {
            let dim = c.int("entity dimension")?;
            let tag = c.int("entity tag")?;
            let parametric = c.int("parametric flag")?;
            let n = c.size("number of nodes in block")?;
            let n = c.check_count(n, if c.binary { 32 } else { 4 }, "nodes")?;
            let mut tags = Vec::with_capacity(n);
            for _ in 0..n {
                tags.push(c.size("node tag")?);
            }
            let extra = if parametric != 0 { dim.max(0) as usize } else { 0 };
            let length = self.length;
            for &t in &tags {
                let pos0 = c.pos;
                let x = [c.double("x")? * length, c.double("y")? * length, c.double("z")? * length];
                for _ in 0..extra {
                    c.double("parametric coordinate")?;
                }
                if self.mesh.node_index.contains_key(&t) {
                    return Err(FeError::Parse { loc: c.loc_at(pos0), msg: format!("node {t} defined twice") });
                }
                let i = self.mesh.add_node(t, x)?;
                if let Some(phys) = self.entity_phys.get(&(dim, tag)) {
                    for &p in phys {
                        self.group_nodes.entry((dim, p)).or_default().push(i);
                    }
                }
            }
        }
        c.expect_end("Nodes")
    }

    fn elements(&mut self, c: &mut Cursor<'_>) -> Result<()> {
        let nblocks = c.size("number of element blocks")?;
        c.size("number of elements")?;
        c.size("min element tag")?;
        c.size("max element tag")?;
        let nblocks = c.check_count(nblocks, if c.binary { 20 } else { 4 }, "element blocks")?;
        for _ in 0..nblocks {
            self.element_block(c)?;
        }
        c.expect_end("Elements")
    }

    fn element_block(&mut self, c: &mut Cursor<'_>) -> Result<()> {
        let bpos = c.pos;
        let dim = c.int("entity dimension")?;
        let tag = c.int("entity tag")?;
        let ty = c.int("element type")?;
        let n = c.size("number of elements in block")?;
        let (kind, nn, _d) =
            gmsh_type(ty).ok_or_else(|| FeError::UnknownElementType { loc: c.loc_at(bpos), name: format!("gmsh type {ty}"), supported: "4 (tet4), 11 (tet10), 5 (hex8), 17 (hex20); lines, triangles, quadrangles and points for sets".into() })?;
        let n = c.check_count(n, if c.binary { 8 * (nn + 1) } else { nn + 1 }, "elements")?;
        let phys = self.entity_phys.get(&(dim, tag)).cloned().unwrap_or_default();
        let mesh = &mut self.mesh;
        for _ in 0..n {
            let pos0 = c.pos;
            let id = c.size("element tag")?;
            let mut nodes = Vec::with_capacity(nn);
            for _ in 0..nn {
                let t = c.size("element node tag")?;
                let i = match mesh.node_index.get(&t) {
                    Some(&i) => i,
                    None => return Err(FeError::UndefinedNode { loc: c.loc_at(pos0), element: id, node: t }),
                };
                nodes.push(i);
            }
            for &p in &phys {
                self.group_nodes.entry((dim, p)).or_default().extend(nodes.iter().copied());
            }
            let Some(k) = kind else {
                self.skipped_lower += 1;
                continue;
            };
            to_abaqus_order(k, &mut nodes);
            if mesh.element_index.contains_key(&id) {
                return Err(FeError::Parse { loc: c.loc_at(pos0), msg: format!("element {id} defined twice") });
            }
            let ei = mesh.elements.len();
            mesh.element_index.insert(id, ei);
            mesh.elements.push(Element { id, kind: k, nodes, property: Property::None });
            for &p in &phys {
                self.group_elems.entry((dim, p)).or_default().push(ei);
            }
        }
        Ok(())
    }

    /// An unknown section, skipped up to its end marker.
    fn skip_section(&mut self, c: &mut Cursor<'_>, name: &str, loc: Location) -> Result<()> {
        let end = format!("$End{name}");
        match find(&c.data[c.pos..], end.as_bytes()) {
            Some(k) => {
                c.pos += k + end.len();
                self.mesh.diagnostics.push(Diagnostic { severity: Severity::Note, loc, msg: format!("section ${name} skipped") });
                Ok(())
            }
            None => Err(FeError::Parse { loc, msg: format!("section ${name} has no {end}") }),
        }
    }

    /// The mesh with its node and element sets named by the physical names.
    fn finish(self, path: &Path) -> Mesh {
        let Reader { mut mesh, phys_names, group_nodes, group_elems, skipped_lower, .. } = self;
        let name_of = |dim: i64, tag: i64| phys_names.get(&(dim, tag)).cloned().unwrap_or_else(|| format!("physical_{dim}_{tag}"));
        for ((dim, tag), mut nodes) in group_nodes {
            nodes.sort_unstable();
            nodes.dedup();
            mesh.node_sets.insert(name_of(dim, tag), nodes);
        }
        for ((dim, tag), mut els) in group_elems {
            els.sort_unstable();
            els.dedup();
            mesh.element_sets.insert(name_of(dim, tag), els);
        }
        if skipped_lower > 0 {
            mesh.diagnostics.push(Diagnostic { severity: Severity::Note, loc: Location::new(path, 0), msg: format!("{skipped_lower} elements of dimension < 3 used only for node sets") });
        }
        mesh
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}
