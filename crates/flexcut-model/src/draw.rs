//! Drawing primitives that force elements offer for recordings. They are plain data in the
//! world frame (SI units), so elements stay independent of any viewer: the recording crate
//! (`flexcut-rerun`) turns them into its own archetypes and colours them.

/// One drawable item of an element, at the evaluated state.
#[derive(Debug, Clone)]
pub struct Drawing {
    /// sub-path under the element's entity, e.g. "rod", "picks", "rock"
    pub path: String,
    pub shape: Shape,
    /// what `values` hold, with unit, e.g. "force [N]" (colour legend)
    pub quantity: &'static str,
    /// the item does not change during a run (e.g. terrain): recorded once
    pub fixed: bool,
}

/// Geometry of a drawing, world frame [m].
#[derive(Debug, Clone)]
pub enum Shape {
    /// line strips, one colour value per strip
    Lines { strips: Vec<Vec<[f64; 3]>>, values: Vec<f64> },
    /// points with a radius [m], one colour value per point
    Points { positions: Vec<[f64; 3]>, radius: f64, values: Vec<f64> },
    /// force vectors [N] at points [m]; the recorder scales them to lengths
    Forces { origins: Vec<[f64; 3]>, forces: Vec<[f64; 3]> },
    /// a triangle mesh, one colour value per vertex (empty: uniform colour)
    Mesh { vertices: Vec<[f64; 3]>, triangles: Vec<[u32; 3]>, values: Vec<f64> },
}

/// The drawings of one element.
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub items: Vec<Drawing>,
}

impl Scene {
    pub fn clear(&mut self) {
        self.items.clear();
    }
    pub fn push(&mut self, path: &str, quantity: &'static str, shape: Shape) {
        self.items.push(Drawing { path: path.to_string(), shape, quantity, fixed: false });
    }
    pub fn push_fixed(&mut self, path: &str, quantity: &'static str, shape: Shape) {
        self.items.push(Drawing { path: path.to_string(), shape, quantity, fixed: true });
    }
}

/// `[x, y, z]` of a vector.
pub fn arr(v: &crate::geom::V3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
