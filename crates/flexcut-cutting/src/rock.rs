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
//! Carving (after each accepted step): a pick whose tip is in the rock removes, in every cell
//! whose centre projects onto the segment its tip travelled (in the plane of the face) within
//! t_d / 2 of it, the rock down to the tip (d = max(d, -x_tip)). The strip width t_d stands for the breakout
//! between neighbouring grooves (the Evans chip that the picks of adjacent lines break out), so
//! adjacent cutting lines clear the face. Resolution error: a carved strip's width is quantised
//! to whole cells, at most one cell (c) too wide or narrow, so removed volumes carry a relative
//! error up to c / t_d; the default c = t_d / 8 keeps it at 12.5 % per strip and far less where
//! strips overlap, and a cut aligned with the grid is exact.
//!
//! A pick's chip is measured on the rock as it was before the pick's own current pass (each
//! cell remembers its depth before the last carving pick's pass), as the uncut chip of milling
//! is: the groove a pick has just cut radially inside its tip is part of the chip it is forming,
//! not free space.
//!
//! Memory is fixed by the grid (24 bytes per cell), so a long run does not grow.

use flexcut_model::ElementHistory;
use flexcut_model::geom::V3;

#[derive(Debug, Clone)]
pub struct RockGrid {
    pub y0: f64,
    pub z0: f64,
    /// c, cell size [m]
    pub cell: f64,
    pub ny: usize,
    pub nz: usize,
    /// removed depth per cell [m], index iy * nz + iz
    pub depth: Vec<f64>,
    /// the depth before the pass of the pick that carved the cell last [m], that pick + 1
    /// (0: none) and when it did [s]: a pick's chip is measured on the rock as it was before its
    /// own current pass
    pub before: Vec<f64>,
    pub owner: Vec<u32>,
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
    pub load_sq: f64,
    pub load_n: u64,
}

impl RockGrid {
    pub fn new(y0: f64, z0: f64, ly: f64, lz: f64, cell: f64, n_picks: usize) -> Self {
        let ny = ((ly / cell).round() as usize).max(1);
        let nz = ((lz / cell).round() as usize).max(1);
        let n = ny * nz;
        Self { y0, z0, cell, ny, nz, depth: vec![0.0; n], before: vec![0.0; n], owner: vec![0; n], when: vec![0.0; n], removed: 0.0, work: 0.0, last_tips: vec![None; n_picks], last_t: None, load_sum: 0.0, load_sq: 0.0, load_n: 0 }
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
    pub fn surface_mesh(&self, origin: &V3, rotation: &flexcut_model::geom::M3, max: usize) -> (Vec<[f64; 3]>, Vec<[u32; 3]>, Vec<f64>) {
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

    pub fn load_variation(&self) -> f64 {
        if self.load_n < 2 || self.load_sum <= 0.0 {
            return 0.0;
        }
        let n = self.load_n as f64;
        let mean = self.load_sum / n;
        let var = (self.load_sq / n - mean * mean).max(0.0);
        var.sqrt() / mean
    }

    /// Depth of a point inside the rock [m] (rock frame): -x - d(y, z); <= 0 outside the rock.
    pub fn inside_depth(&self, p: &V3) -> f64 {
        match self.index(p.y, p.z) {
            Some(i) => -p.x - self.depth[i],
            None => -1.0,
        }
    }

    /// The same as pick `pick` sees it at time t [s]: cells it carved itself less than `pass`
    /// seconds ago count at their depth before its pass.
    pub fn inside_depth_for(&self, p: &V3, pick: usize, t: f64, pass: f64) -> f64 {
        match self.index(p.y, p.z) {
            Some(i) => {
                let own = self.owner[i] == pick as u32 + 1 && t - (self.when[i] as f64) < pass;
                -p.x - if own { self.before[i] } else { self.depth[i] }
            }
            None => -1.0,
        }
    }

    /// Chip thickness [m] of pick `pick`'s tip at `tip` whose shank points along `axis` (unit,
    /// from the head towards the tip, rock frame) at time t: the length of rock from the tip
    /// back along -axis to the free surface as it was before this pick's current pass (see
    /// `inside_depth_for`), found by marching in steps of c / 2 (a cell is at least half a step wide along any ray through
    /// it, so only a corner clipped by the ray can be missed) and bisecting; capped at `h_max`.
    pub fn chip_thickness(&self, tip: &V3, axis: &V3, h_max: f64, pick: usize, t: f64, pass: f64) -> f64 {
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

    /// Carves the strip of half-width `half` swept by a tip moving a -> b (rock frame): every
    /// cell whose centre projects onto the segment (in the face plane) within `half` of it is
    /// cut down to the tip depth interpolated there. No end caps: the rock ahead of the tip
    /// stays intact for the next evaluation. Returns the removed volume [m^3].
    pub fn carve(&mut self, a: &V3, b: &V3, half: f64, pick: usize, t: f64, pass: f64) -> f64 {
        let (dy, dz) = (b.y - a.y, b.z - a.z);
        let len2 = dy * dy + dz * dz;
        if len2 < 1e-24 {
            return 0.0;
        }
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
                if (yc - py).hypot(zc - pz) > half {
                    continue;
                }
                let cut_to = -(a.x + tau * (b.x - a.x));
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
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let v = g.carve(&V3::new(-0.01, 0.1, 0.1), &V3::new(-0.01, 0.9, 0.1), 0.02, 0, 0.0, 1.0);
        // the segment's end cells are counted by their centres: exact for a cut that starts
        // and ends on cell boundaries
        let want = 0.01 * 0.8 * 0.04;
        assert!((v - want).abs() / want < 1e-12, "{v} vs {want}");
        assert!((g.removed - v).abs() < 1e-15);
    }
}
