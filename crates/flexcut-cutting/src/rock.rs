//! The rock face as a depth grid, carved as picks pass.
//!
//! In the rock frame (a marker, usually on the ground) the intact face is the plane x = 0 with
//! the rock at x < 0 (the frame's x axis points out of the rock, towards the machine). A grid of
//! square cells of size c over [y0, y0 + L_y] x [z0, z0 + L_z] stores the removed depth d >= 0 of
//! each cell: the rock occupies x < -d(y, z). Outside the grid there is no rock.
//!
//! The grid is 2.5-D: choose the rock frame so that its x axis points against the direction in
//! which the head advances into the rock (sumping into a face: the face normal; a transverse
//! head or drum: the face normal; a longitudinal head swinging sideways: against the swing, with
//! the grid spanning the face plane), so that every cutting line carves its own columns.
//!
//! Carving (after each accepted step): a pick whose tip is in the rock removes rock in every cell
//! whose centre projects onto the segment its tip travelled (in the plane of the face), with
//! one of two groove cross-sections ([`Groove`]):
//! - `Strip`: within t_d / 2 of the segment, down to the tip (d = max(d, -x_tip)). The strip
//!   width t_d stands for the breakout between neighbouring grooves, so adjacent cutting lines
//!   clear the face (the pick-force formula's reading: t_d is in its coefficients).
//!   Resolution error: a strip's width is quantised to whole cells, at most one cell (c) too
//!   wide or narrow, so removed volumes carry a relative error up to c / t_d; the default
//!   c = t_d / 8 keeps it at 12.5 % per strip and far less where strips overlap, and a cut
//!   aligned with the grid is exact.
//! - `Breakout` (Evans chip, study 001 section 3.2.3): a flat bottom of width w under the tip and
//!   breakout planes rising at psi from the face normal on both sides, d = max(d, -x_tip -
//!   max(0, r - w/2) / tan psi) at lateral distance r from the segment. Where the planes of
//!   neighbouring picks intersect, the rock between them is gone, which is the breakout plane
//!   representation the study uses for the collaboration of adjacent picks. The planes are
//!   carved out to w/2 + tan psi min(D, h_0 + t_d / tan psi) (D the tip's depth below the intact
//!   face, h_0 its depth below the carved surface at the tip): a wall reaches through the
//!   neighbouring lines' ridges but not across the whole face (assumption that bounds the cost;
//!   exact for any first cut into intact rock). Resolution error: the profile is sampled at
//!   cell centres (the midpoint rule on a piecewise-linear section), at most c^2 (2 / tan psi) / 8
//!   at the apex and c^2 / (8 tan psi) at each edge, i.e. below 2.5 % of the section for
//!   c <= h / 3.
//!
//! Effective depth of cut (study 001 eq. 6, Hekimoglu): doc_eff = doc_theo A_eff / A_theo, with
//! A_theo the pick's breakout section of depth h_0 in a face that is flat at the surface level
//! d_0 under its tip, h_0 (w + h_0 tan psi), and A_eff the part of that section that is still rock
//! ([`RockGrid::section_areas`]). A_eff <= A_theo by construction: ridges that stand above d_0
//! are not counted (the theoretical chip is the unrelieved one).
//!
//! A pick's chip is measured on the rock as it was before the pick's own current pass (each
//! cell remembers its depth before the last carving pick's pass), as the uncut chip of milling
//! is: the groove a pick has just cut radially inside its tip is part of the chip it is forming,
//! not free space.
//!
//! Memory is fixed by the grid (24 bytes per cell), so a long run does not grow.

use flexcut_model::ElementHistory;
use flexcut_model::geom::V3;

/// The cross-section a pick carves (module notes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Groove {
    /// flat, `width` = t_d [m] wide, to the tip's depth
    Strip {
        /// t_d [m]
        width: f64,
    },
    /// the Evans chip: a bottom w = 2 `half_bottom` [m] wide under the tip, breakout planes at
    /// psi from the face normal (`tan_psi` = tan psi [-]); `spacing` = t_d [m] bounds how far
    /// the planes are carved (module notes)
    Breakout {
        /// w / 2 [m]
        half_bottom: f64,
        /// tan psi [-]
        tan_psi: f64,
        /// t_d [m]
        spacing: f64,
    },
}

/// The rock face as a grid of removed depths (module notes).
#[derive(Debug, Clone)]
pub(crate) struct RockGrid {
    /// grid corner in the rock frame's y [m]
    pub y0: f64,
    /// grid corner in the rock frame's z [m]
    pub z0: f64,
    /// c, cell size [m]
    pub cell: f64,
    /// cells along y
    pub ny: usize,
    /// cells along z
    pub nz: usize,
    /// removed depth per cell [m], index iy * nz + iz
    pub depth: Vec<f64>,
    /// the depth before the pass of the pick that carved the cell last [m], that pick + 1
    /// (0: none) and when it did [s]: a pick's chip is measured on the rock as it was before its
    /// own current pass
    pub before: Vec<f64>,
    /// the pick that carved the cell last, + 1 (0: none)
    pub owner: Vec<u32>,
    /// when it did [s]
    pub when: Vec<f32>,
    /// total removed volume [m^3]
    pub removed: f64,
    /// work done by the cutting forces on the rock [J] (integral of the cutting power)
    pub work: f64,
    /// tip positions (rock frame) at the end of the last accepted step, per pick
    pub last_tips: Vec<Option<V3>>,
    /// time of the last commit [s]
    pub last_t: Option<f64>,
    /// sum, sum of squares and count of the head's resultant load |F| [N] over the committed
    /// steps: the load variation coefficient std / mean of study 000
    pub load_sum: f64,
    /// sum of |F|^2 [N^2]
    pub load_sq: f64,
    /// steps counted
    pub load_n: u64,
}

impl RockGrid {
    /// An intact face: the grid from corner (y0, z0) over L_y x L_z [m] in cells of `cell` [m],
    /// for `n_picks` picks.
    pub(crate) fn new(y0: f64, z0: f64, ly: f64, lz: f64, cell: f64, n_picks: usize) -> Self {
        let ny = ((ly / cell).round() as usize).max(1);
        let nz = ((lz / cell).round() as usize).max(1);
        let n = ny * nz;
        Self { y0, z0, cell, ny, nz, depth: vec![0.0; n], before: vec![0.0; n], owner: vec![0; n], when: vec![0.0; n], removed: 0.0, work: 0.0, last_tips: vec![None; n_picks], last_t: None, load_sum: 0.0, load_sq: 0.0, load_n: 0 }
    }

    /// Sets the removed depth of every cell from a profile: depths `d` [m] at rock-frame
    /// heights `z` [m] (increasing), linear between its points and constant beyond its ends
    /// (cell centres). The profile is the rock as it was before the run; its volume is not
    /// counted as removed.
    pub(crate) fn set_profile(&mut self, z: &[f64], d: &[f64]) {
        for iz in 0..self.nz {
            let d = flexcut_model::interp_clamped(z, d, self.z0 + (iz as f64 + 0.5) * self.cell);
            for iy in 0..self.ny {
                self.depth[iy * self.nz + iz] = d;
                self.before[iy * self.nz + iz] = d;
            }
        }
    }

    fn index(&self, y: f64, z: f64) -> Option<usize> {
        let iy = ((y - self.y0) / self.cell).floor();
        let iz = ((z - self.z0) / self.cell).floor();
        if iy < 0.0 || iz < 0.0 || iy >= self.ny as f64 || iz >= self.nz as f64 {
            return None;
        }
        Some(iy as usize * self.nz + iz as usize)
    }

    /// std / mean of the committed head loads [-] (0 before any load).
    /// The carved face as a triangle mesh in the world [m] (rock frame at `origin`, `rotation`),
    /// with the removed depth [m] per vertex: cells are max-pooled into at most `max` x `max`
    /// vertices so that deep grooves stay visible when drawn coarser than the grid.
    pub(crate) fn surface_mesh(&self, origin: &V3, rotation: &flexcut_model::geom::M3, max: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<f64>) {
        let (sy, sz) = (self.ny.div_ceil(max.max(2)).max(1), self.nz.div_ceil(max.max(2)).max(1));
        let (my, mz) = (self.ny.div_ceil(sy), self.nz.div_ceil(sz));
        let mut v = Vec::with_capacity(my * mz);
        let mut d = Vec::with_capacity(my * mz);
        for by in 0..my {
            for bz in 0..mz {
                let mut dm: f64 = 0.0;
                for iy in by * sy..((by + 1) * sy).min(self.ny) {
                    for iz in bz * sz..((bz + 1) * sz).min(self.nz) {
                        dm = dm.max(self.depth[iy * self.nz + iz]);
                    }
                }
                let y = self.y0 + self.cell * ((by * sy) as f64 + 0.5 * (((by + 1) * sy).min(self.ny) - by * sy) as f64);
                let z = self.z0 + self.cell * ((bz * sz) as f64 + 0.5 * (((bz + 1) * sz).min(self.nz) - bz * sz) as f64);
                let w = origin + rotation * V3::new(-dm, y, z);
                v.push([w.x, w.y, w.z]);
                d.push(dm);
            }
        }
        let mut t = Vec::with_capacity(2 * my * mz);
        for by in 0..my.saturating_sub(1) {
            for bz in 0..mz.saturating_sub(1) {
                let a = (by * mz + bz) as u32;
                let b = a + mz as u32;
                t.push([a, b, b + 1]);
                t.push([a, b + 1, a + 1]);
            }
        }
        (v, t, d)
    }

    /// The load variation coefficient std / mean of |F| over the committed steps [-] (0 before
    /// two steps).
    pub(crate) fn load_variation(&self) -> f64 {
        if self.load_n < 2 || self.load_sum <= 0.0 {
            return 0.0;
        }
        let n = self.load_n as f64;
        let mean = self.load_sum / n;
        let var = (self.load_sq / n - mean * mean).max(0.0);
        var.sqrt() / mean
    }

    /// Depth of a point inside the rock [m] (rock frame): -x - d(y, z); <= 0 outside the rock.
    pub(crate) fn inside_depth(&self, p: &V3) -> f64 {
        match self.index(p.y, p.z) {
            Some(i) => -p.x - self.depth[i],
            None => -1.0,
        }
    }

    /// The same as pick `pick` sees it at time t [s]: cells it carved itself less than `pass`
    /// seconds ago count at their depth before its pass.
    pub(crate) fn inside_depth_for(&self, p: &V3, pick: usize, t: f64, pass: f64) -> f64 {
        self.depth_seen(p.y, p.z, pick, t, pass).map(|d| -p.x - d).unwrap_or(-1.0)
    }

    /// Chip thickness [m] of pick `pick`'s tip at `tip` whose shank points along `axis` (unit,
    /// from the head towards the tip, rock frame) at time t: the length of rock from the tip
    /// back along -axis to the free surface as it was before this pick's current pass (see
    /// `inside_depth_for`), found by marching in steps of c / 2 (a cell is at least half a step wide along any ray through
    /// it, so only a corner clipped by the ray can be missed) and bisecting; capped at `h_max`.
    pub(crate) fn chip_thickness(&self, tip: &V3, axis: &V3, h_max: f64, pick: usize, t: f64, pass: f64) -> f64 {
        let inside = |p: &V3| self.inside_depth_for(p, pick, t, pass) > 0.0;
        if !inside(tip) {
            return 0.0;
        }
        let step = 0.5 * self.cell;
        let mut s_in = 0.0;
        let mut s = step;
        while s <= h_max {
            if !inside(&(tip - axis * s)) {
                let mut s_out = s;
                for _ in 0..32 {
                    let mid = 0.5 * (s_in + s_out);
                    if inside(&(tip - axis * mid)) {
                        s_in = mid;
                    } else {
                        s_out = mid;
                    }
                }
                return 0.5 * (s_in + s_out);
            }
            s_in = s;
            s += step;
        }
        h_max
    }

    /// Depth removed at (y, z) [m] as pick `pick` sees it at time t (cells it carved itself less
    /// than `pass` seconds ago at their depth before its pass); None outside the grid.
    fn depth_seen(&self, y: f64, z: f64, pick: usize, t: f64, pass: f64) -> Option<f64> {
        self.index(y, z).map(|i| {
            let own = self.owner[i] == pick as u32 + 1 && t - (self.when[i] as f64) < pass;
            if own { self.before[i] } else { self.depth[i] }
        })
    }

    /// (A_eff, A_theo) [m^2] of the breakout section of pick `pick` at `tip` (rock frame), its
    /// section across the unit direction `lateral` (in the face plane, (y, z)): A_theo =
    /// h_0 (w + h_0 tan psi) for the tip h_0 below the surface level d_0 under it, A_eff the part
    /// of that section between d_0 and the breakout profile that is still rock (midpoint rule
    /// at steps of c / 4). None when the tip is not below the surface or outside the grid.
    pub(crate) fn section_areas(&self, tip: &V3, lateral: (f64, f64), g: &Groove, pick: usize, t: f64, pass: f64) -> Option<(f64, f64)> {
        let Groove::Breakout { half_bottom, tan_psi, .. } = *g else { return None };
        let d0 = self.depth_seen(tip.y, tip.z, pick, t, pass)?;
        let h0 = -tip.x - d0;
        if h0 <= 0.0 {
            return None;
        }
        let a_theo = h0 * (2.0 * half_bottom + h0 * tan_psi);
        let r_max = half_bottom + h0 * tan_psi;
        // an even count puts the V's apex on a sample boundary: exact on a flat face
        let n = ((2.0 * r_max / (0.25 * self.cell)).ceil() as usize).max(8).next_multiple_of(2);
        let dr = 2.0 * r_max / n as f64;
        let mut a_eff = 0.0;
        for k in 0..n {
            let r = -r_max + (k as f64 + 0.5) * dr;
            // the profile's depth below d_0 at r, and the rock's there (none outside the grid)
            let p = h0 - (r.abs() - half_bottom).max(0.0) / tan_psi;
            if p <= 0.0 {
                continue;
            }
            let Some(d) = self.depth_seen(tip.y + r * lateral.0, tip.z + r * lateral.1, pick, t, pass) else { continue };
            a_eff += (p - (d - d0).max(0.0)).max(0.0) * dr;
        }
        Some((a_eff.min(a_theo), a_theo))
    }

    /// Carves the groove swept by a tip moving a -> b (rock frame) with cross-section `g`:
    /// every cell whose centre projects onto the segment (in the face plane) within its
    /// half-width is cut down to the profile under the tip depth interpolated there (see the
    /// module notes). No end caps: the rock ahead of the tip stays intact for the next
    /// evaluation. Returns the removed volume [m^3].
    pub(crate) fn carve(&mut self, a: &V3, b: &V3, g: &Groove, pick: usize, t: f64, pass: f64) -> f64 {
        let (dy, dz) = (b.y - a.y, b.z - a.z);
        let len2 = dy * dy + dz * dz;
        if len2 < 1e-24 {
            return 0.0;
        }
        let half = match *g {
            Groove::Strip { width } => 0.5 * width,
            Groove::Breakout { half_bottom, tan_psi, spacing } => {
                let reach = |p: &V3| {
                    let d_abs = (-p.x).max(0.0);
                    let h0 = self.index(p.y, p.z).map(|i| d_abs - self.depth[i]).unwrap_or(d_abs).max(0.0);
                    d_abs.min(h0 + spacing / tan_psi)
                };
                half_bottom + tan_psi * reach(a).max(reach(b))
            }
        };
        let (ymin, ymax) = (a.y.min(b.y) - half, a.y.max(b.y) + half);
        let (zmin, zmax) = (a.z.min(b.z) - half, a.z.max(b.z) + half);
        let iy0 = (((ymin - self.y0) / self.cell).floor() as isize).max(0);
        let iy1 = (((ymax - self.y0) / self.cell).floor() as isize).min(self.ny as isize - 1);
        let iz0 = (((zmin - self.z0) / self.cell).floor() as isize).max(0);
        let iz1 = (((zmax - self.z0) / self.cell).floor() as isize).min(self.nz as isize - 1);
        let mut removed = 0.0;
        for iy in iy0..=iy1 {
            for iz in iz0..=iz1 {
                let yc = self.y0 + (iy as f64 + 0.5) * self.cell;
                let zc = self.z0 + (iz as f64 + 0.5) * self.cell;
                let tau = ((yc - a.y) * dy + (zc - a.z) * dz) / len2;
                if !(0.0..1.0).contains(&tau) {
                    continue;
                }
                let (py, pz) = (a.y + tau * dy, a.z + tau * dz);
                let r = (yc - py).hypot(zc - pz);
                if r > half {
                    continue;
                }
                let mut cut_to = -(a.x + tau * (b.x - a.x));
                if let Groove::Breakout { half_bottom, tan_psi, .. } = *g {
                    cut_to -= (r - half_bottom).max(0.0) / tan_psi;
                }
                let i = iy as usize * self.nz + iz as usize;
                if cut_to > self.depth[i] {
                    removed += (cut_to - self.depth[i]) * self.cell * self.cell;
                    let own = self.owner[i] == pick as u32 + 1 && t - (self.when[i] as f64) < pass;
                    if !own {
                        self.before[i] = self.depth[i];
                        self.owner[i] = pick as u32 + 1;
                    }
                    self.when[i] = t as f32;
                    self.depth[i] = cut_to;
                }
            }
        }
        self.removed += removed;
        removed
    }
}

impl ElementHistory for RockGrid {
    fn clone_box(&self) -> Box<dyn ElementHistory> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
    fn memory_bytes(&self) -> usize {
        self.depth.len() * 24 + self.last_tips.len() * 32
    }
    fn save(&self) -> Option<Vec<u8>> {
        Some(self.to_bytes())
    }
}

/// Tag of a saved rock grid, version 1 (`RockGrid::to_bytes`).
const SAVED_TAG: &[u8; 8] = b"ROCKGRD1";

impl RockGrid {
    /// Every field, little-endian, after `SAVED_TAG`: what a resumed run needs to carve on
    /// exactly as the interrupted one would have.
    pub(crate) fn to_bytes(&self) -> Vec<u8> {
        let n = self.depth.len();
        let mut b = Vec::with_capacity(64 + n * 24 + self.last_tips.len() * 25);
        b.extend_from_slice(SAVED_TAG);
        for v in [self.y0, self.z0, self.cell] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in [self.ny as u64, self.nz as u64, self.last_tips.len() as u64] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in self.depth.iter().chain(&self.before) {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in &self.owner {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in &self.when {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for v in [self.removed, self.work, self.load_sum, self.load_sq] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.extend_from_slice(&self.load_n.to_le_bytes());
        b.push(self.last_t.is_some() as u8);
        b.extend_from_slice(&self.last_t.unwrap_or(0.0).to_le_bytes());
        for t in &self.last_tips {
            b.push(t.is_some() as u8);
            for v in t.map(|t| [t.x, t.y, t.z]).unwrap_or([0.0; 3]) {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        b
    }

    /// Reads `to_bytes` back into a grid shaped like `like` (the element's intact rock): the
    /// origin, cell size, cell counts and pick count must agree.
    pub(crate) fn from_bytes(bytes: &[u8], like: &RockGrid) -> Result<RockGrid, String> {
        let mut r = Reader { b: bytes, at: 0 };
        if r.take(8)? != SAVED_TAG {
            return Err("not a saved rock grid (tag ROCKGRD1 missing)".into());
        }
        let (y0, z0, cell) = (r.f64()?, r.f64()?, r.f64()?);
        let (ny, nz, picks) = (r.u64()? as usize, r.u64()? as usize, r.u64()? as usize);
        if (y0, z0, cell, ny, nz, picks) != (like.y0, like.z0, like.cell, like.ny, like.nz, like.last_tips.len()) {
            return Err(format!(
                "the saved rock ({ny} x {nz} cells of {cell} m at y0 = {y0} m, z0 = {z0} m, {picks} picks) is not this element's ({} x {} cells of {} m at y0 = {} m, z0 = {} m, {} picks)",
                like.ny,
                like.nz,
                like.cell,
                like.y0,
                like.z0,
                like.last_tips.len()
            ));
        }
        let n = ny * nz;
        // the counts above were checked against the model: the lengths below are bounded
        let mut g = like.clone();
        for v in g.depth.iter_mut().chain(g.before.iter_mut()) {
            *v = r.f64()?;
        }
        for v in g.owner.iter_mut() {
            *v = u32::from_le_bytes(r.take(4)?.try_into().unwrap());
        }
        for v in g.when.iter_mut() {
            *v = f32::from_le_bytes(r.take(4)?.try_into().unwrap());
        }
        debug_assert_eq!(g.depth.len(), n);
        g.removed = r.f64()?;
        g.work = r.f64()?;
        g.load_sum = r.f64()?;
        g.load_sq = r.f64()?;
        g.load_n = r.u64()?;
        let has_t = r.take(1)?[0] != 0;
        let t = r.f64()?;
        g.last_t = has_t.then_some(t);
        for tip in g.last_tips.iter_mut() {
            let has = r.take(1)?[0] != 0;
            let v = V3::new(r.f64()?, r.f64()?, r.f64()?);
            *tip = has.then_some(v);
        }
        if r.at != bytes.len() {
            return Err(format!("{} bytes after the saved rock grid", bytes.len() - r.at));
        }
        if !g.depth.iter().chain(&g.before).all(|v| v.is_finite()) {
            return Err("the saved rock grid holds non-finite depths".into());
        }
        Ok(g)
    }
}

/// Little-endian reads with a bounds check.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.b.len()).ok_or_else(|| format!("saved rock grid cut short at byte {} of {}", self.at, self.b.len()))?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A carved grid written by `to_bytes` reads back field for field; a grid of another shape
    /// and a cut file are refused.
    #[test]
    fn a_saved_grid_reads_back_exactly() {
        let mut g = RockGrid::new(0.0, -0.05, 0.6, 0.1, 0.001, 2);
        g.carve(&V3::new(-0.01, 0.05, 0.0003), &V3::new(-0.01, 0.55, 0.0003), &Groove::Strip { width: 0.02 }, 1, 0.25, 1.0);
        g.last_tips[1] = Some(V3::new(-0.01, 0.55, 0.0003));
        g.last_t = Some(0.25);
        g.load_n = 7;
        let b = g.to_bytes();
        let r = RockGrid::from_bytes(&b, &RockGrid::new(0.0, -0.05, 0.6, 0.1, 0.001, 2)).unwrap();
        assert_eq!(r.depth, g.depth);
        assert_eq!(r.before, g.before);
        assert_eq!(r.owner, g.owner);
        assert_eq!(r.when, g.when);
        assert_eq!((r.removed, r.work, r.load_n, r.last_t), (g.removed, g.work, g.load_n, g.last_t));
        assert_eq!(r.last_tips, g.last_tips);
        assert!(RockGrid::from_bytes(&b, &RockGrid::new(0.0, -0.05, 0.6, 0.1, 0.002, 2)).unwrap_err().contains("not this element's"));
        assert!(RockGrid::from_bytes(&b[..b.len() - 3], &RockGrid::new(0.0, -0.05, 0.6, 0.1, 0.001, 2)).unwrap_err().contains("cut short"));
    }

    /// A tip 10 mm below the intact face with its shank along +x (pointing out of... into the
    /// rock from outside): the chip is the 10 mm of rock between it and the face.
    #[test]
    fn chip_thickness_below_a_flat_face() {
        let g = RockGrid::new(-1.0, -1.0, 2.0, 2.0, 0.005, 1);
        let tip = V3::new(-0.010, 0.1, 0.2);
        let h = g.chip_thickness(&tip, &V3::new(-1.0, 0.0, 0.0), 0.2, 0, 0.0, 1.0);
        assert!((h - 0.010).abs() < 1e-9, "{h}");
        // a shank at 60 degrees to the face normal sees 10 mm / cos 60 deg
        let ax = V3::new(-0.5, 3f64.sqrt() / 2.0, 0.0);
        let h = g.chip_thickness(&tip, &ax, 0.2, 0, 0.0, 1.0);
        assert!((h - 0.020).abs() < 1e-9, "{h}");
        assert_eq!(g.chip_thickness(&V3::new(0.001, 0.0, 0.0), &ax, 0.2, 0, 0.0, 1.0), 0.0);
    }

    /// A straight groove aligned with the grid: depth x length x width exactly.
    #[test]
    fn carved_volume_of_an_aligned_straight_cut() {
        let mut g = RockGrid::new(0.0, 0.0, 1.0, 0.2, 0.005, 1);
        // width 0.04 m centred on a cell boundary (z = 0.1): 8 cells of 5 mm across
        let v = g.carve(&V3::new(-0.01, 0.1, 0.1), &V3::new(-0.01, 0.9, 0.1), &Groove::Strip { width: 0.04 }, 0, 0.0, 1.0);
        // the segment's end cells are counted by their centres: exact for a cut that starts
        // and ends on cell boundaries
        let want = 0.01 * 0.8 * 0.04;
        assert!((v - want).abs() / want < 1e-12, "{v} vs {want}");
        assert!((g.removed - v).abs() < 1e-15);
    }

    /// An initial profile: linear between its points at the cell centres, constant beyond,
    /// uniform across y, and not counted as removed rock.
    #[test]
    fn initial_profile_sets_the_depth_by_z() {
        let mut g = RockGrid::new(0.0, 0.0, 0.1, 0.1, 0.01, 1);
        g.set_profile(&[0.02, 0.06], &[0.0, 0.04]);
        let d = |iy: usize, iz: usize| g.depth[iy * g.nz + iz];
        // cell centres z = 0.005, 0.015 (before the first point), 0.025 .. 0.055, 0.065 (beyond)
        assert_eq!(d(3, 0), 0.0);
        assert!((d(3, 3) - 0.015).abs() < 1e-15 && (d(7, 3) - 0.015).abs() < 1e-15);
        assert!((d(0, 9) - 0.04).abs() < 1e-15);
        assert_eq!(g.removed, 0.0);
        assert!((g.inside_depth(&V3::new(-0.02, 0.05, 0.035)) - 0.005).abs() < 1e-15);
    }

    const TAN60: f64 = 1.7320508075688772;

    /// One Evans groove (w = 0, psi = 60 deg) 10 mm deep cut 0.5 m into intact rock: the V of
    /// section h^2 tan psi = 173.205 mm^2, within the midpoint-rule bound of the module notes
    /// (apex c^2 (2 / tan psi) / 8 + two edges c^2 / (8 tan psi), c = 1 mm: 0.577 mm^2).
    #[test]
    fn breakout_groove_volume_is_the_v_section() {
        let mut g = RockGrid::new(0.0, -0.05, 0.6, 0.1, 0.001, 1);
        let groove = Groove::Breakout { half_bottom: 0.0, tan_psi: TAN60, spacing: 0.02 };
        // z = 0.0003: off the cell centres and boundaries
        let v = g.carve(&V3::new(-0.01, 0.05, 0.0003), &V3::new(-0.01, 0.55, 0.0003), &groove, 0, 0.0, 1.0);
        let (area, bound) = (1e-4 * TAN60, 1e-6 * (2.0 / TAN60 + 2.0 / TAN60) / 8.0);
        assert!((v / 0.5 - area).abs() <= bound, "{} vs {area} m^2", v / 0.5);
        // its depth profile: 10 mm at the centre, gone at 17.32 mm to the side
        let d = |z: f64| g.depth[g.index(0.3, z).unwrap()];
        assert!((d(0.0005) - (0.01 - 0.0002 / TAN60)).abs() < 1e-12);
        assert_eq!(d(0.0185), 0.0);
    }

    /// Study 001 eq. 6 with the breakout plane technique, by hand: a pick 10 mm deep beside
    /// the 10 mm Evans groove (psi = 60 deg, w = 0) of the neighbouring line s = 20 mm away.
    /// Alone it would remove A_theo = h^2 tan psi = 173.205 mm^2; the two Vs overlap in the
    /// triangle above the intersection of their walls (at s / 2), whose width at the face is
    /// 2 h tan psi - s = 14.641 mm and whose height is that / (2 tan psi), so
    ///   A_eff = A_theo - (2 h tan psi - s)^2 / (4 tan psi) = 173.205 - 30.940 = 142.265 mm^2,
    ///   doc_eff / doc_theo = 0.82137.
    #[test]
    fn effective_area_beside_a_neighbouring_groove_matches_the_hand_computed_overlap() {
        let mut g = RockGrid::new(0.0, -0.1, 0.6, 0.2, 0.00025, 2);
        let groove = Groove::Breakout { half_bottom: 0.0, tan_psi: TAN60, spacing: 0.02 };
        g.carve(&V3::new(-0.01, 0.05, 0.0), &V3::new(-0.01, 0.55, 0.0), &groove, 0, 0.0, 1.0);
        let (h, s) = (0.010, 0.020);
        let overlap = (2.0 * h * TAN60 - s).powi(2) / (4.0 * TAN60);
        let want = (h * h * TAN60 - overlap, h * h * TAN60);
        assert!((want.0 / want.1 - 0.82137).abs() < 1e-5);
        let (a_eff, a_theo) = g.section_areas(&V3::new(-h, 0.3, s), (0.0, 1.0), &groove, 1, 0.0, 1.0).unwrap();
        assert!((a_theo - want.1).abs() < 1e-15, "{a_theo}");
        // the neighbour's V is sampled at c = 0.25 mm: its kinks (c^2 / 8 each) bound the error
        assert!((a_eff - want.0).abs() < 3.0 * 0.00025f64.powi(2), "{a_eff} vs {} m^2", want.0);
        // far from the groove the face is intact: the whole theoretical chip
        let (a_eff, _) = g.section_areas(&V3::new(-h, 0.3, -0.06), (0.0, 1.0), &groove, 1, 0.0, 1.0).unwrap();
        assert!((a_eff - want.1).abs() / want.1 < 1e-12);
        // a tip above the groove's bottom is not in the rock: no section
        assert!(g.section_areas(&V3::new(-0.005, 0.3, 0.0), (0.0, 1.0), &groove, 1, 0.0, 1.0).is_none());
    }
}
