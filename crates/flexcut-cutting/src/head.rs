//! Cutting head or drum (`<flexcut:cutting_head>`): picks on a body marker against a carved
//! rock face, with a cutting-force plug-in.
//!
//! Head frame = the head marker: z is the rotation axis, the origin the head centroid. The
//! head's rotation is the body's own (a revolute joint with a driver spins it), so every pick
//! tip follows the actual motion: rotation, swing, lift, sumping, tractor advance and the
//! structure's vibration. Pick i sits at axial position a_i, tip radius r_i and position angle
//! phi_i; its shank axis is the radial direction tilted by eps_i towards +z:
//!   tip  p_i = o + R (r_i cos phi_i, r_i sin phi_i, a_i)
//!   axis e_i = R (cos eps_i cos phi_i, cos eps_i sin phi_i, sin eps_i)
//! Its velocity relative to the rock, without its component along the shank (penetration),
//! gives the cutting direction t and the cutting speed v_c; the chip thickness h is the rock
//! between the tip and the free surface back along -e_i, on the carved depth grid as it was
//! before this pick's current pass (`rock.rs`). With Evans grooves (`breakout="evans"`) the
//! plug-in sees the effective depth of cut h A_eff / A_theo of the pick's breakout section
//! across its cutting direction (study 001 eq. 6; `rock.rs`), with the measured h as the
//! impact penalty's indentation. On an engaged pick (h > 0) the plug-in's forces act as
//!   f_i = -Z t - Y n - X sgn(v . a) a,   n = e_i without its t component, a = R z
//! (Z against the motion, faded out below a cutting speed of 1 mm/s, Y pushing the pick out of
//! the intact rock, X against the lateral slide along the head axis, sgn regularised over
//! 1 mm/s). They are summed into the force and
//! the moment about the head centroid on the head marker; the rock marker takes the reaction.
//! Cutting torque T = -M . a, head speed omega = (w_head - w_rock) . a, cutting power
//! P = -sum f_i . v_i (which is T omega plus the work of the swing and sump motion).

use std::f64::consts::PI;

use flexcut_model::draw::arr;
use flexcut_model::geom::{M3, V3};
use flexcut_model::params::{Param, Range, p};
use flexcut_model::{Attrs, ElementContext, ElementHistory, ElementOutput, ForceElement, Problem, Shape};

/// Picks on one head at most [-]: the largest surface-miner drums carry a few hundred; a count
/// beyond this is a typing error, and each pick costs memory and time in every evaluation.
pub(crate) const MAX_PICKS: usize = 10_000;

/// Vertices per side of the drawn rock face at most: the carved grid is max-pooled down to it,
/// so a recording of a fine grid stays small (drawing only; the forces use the full grid).
const ROCK_MESH_MAX: usize = 96;

use crate::forces::{CuttingModel, PickFormula, PickInput, Shao};
use crate::rock::{Groove, RockGrid};

/// The attributes of `<flexcut:cutting_head>`. Angles in degrees as written in the file.
pub(crate) const PARAMS: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the element's name, unique"),
    p("marker", "", "-", Range::Marker, "", "the head frame: z the rotation axis, origin the head centroid"),
    p("rock", "", "-", Range::Marker, "", "the rock frame: the intact face is its plane x = 0, the rock at x < 0 (rock.rs)"),
    p("model", "", "-", Range::Word(&["pick_formula", "shao"]), "pick_formula", "the cutting-force plug-in: the pick-force formula (study 000) or Shao's model (study 001)"),
    p("picks", "", "-", Range::Text, "", "explicit picks `a r phi [attack tilt [k_t]]; ...` (m, m, deg, deg, deg, -) instead of generated ones"),
    p("lines", "", "-", Range::Integer(1, MAX_PICKS as u64), "", "cutting lines of generated picks, spacing apart from a = 0"),
    p("starts", "", "-", Range::Integer(1, MAX_PICKS as u64), "1", "picks per cutting line, evenly around"),
    p("radius", "r", "m", Range::Positive, "", "tip radius of generated picks at a = 0, and the envelope of the pick tips"),
    p("radius_end", "r_end", "m", Range::Positive, "radius", "tip radius of the last generated line (a cone)"),
    p("length", "", "m", Range::NonNegative, "largest pick a", "axial length of the head's envelope"),
    p("lead", "", "deg", Range::Real, "30", "turn of each generated cutting line from the previous (spiral)"),
    p("attack", "theta_a", "deg", Range::Real, "45", "attack angle of generated picks (and of explicit ones that give none)"),
    p("tilt", "eps", "deg", Range::Real, "0", "tilt of the shank axis towards +z"),
    p("spacing", "t_d", "m", Range::Positive, "", "spacing between cutting lines"),
    p("pk", "p_k", "Pa", Range::Positive, "485e6", "contact strength of the rock: study 000's bench rock"),
    p("kt", "k_t", "-", Range::Positive, "1.50", "pick type coefficient of the pick-force formula: study 000's seed value"),
    p("ks", "k_s", "-", Range::Positive, "1.98", "pick geometry coefficient: study 000's seed value"),
    p("ky", "k_y", "-", Range::Positive, "0.63", "cutting angle coefficient: study 000's seed value"),
    p("blunt_area", "S", "m^2", Range::NonNegative, "20e-6", "projected blunt-edge area of a pick: study 000's seed value"),
    p("c1", "C_1", "-", Range::Real, "1.0", "lateral force coefficient of the pick-force formula: study 000's seed value"),
    p("c2", "C_2", "-", Range::Positive, "0.1", "lateral force coefficient: study 000's seed value"),
    p("c3", "C_3", "-", Range::Real, "0.2", "lateral force coefficient: study 000's seed value"),
    p("impact_stiffness", "k_ind", "N/m", Range::NonNegative, "22e6", "Shao's pick-rock impact stiffness: study 001 eq. 8 (22 000 N/mm, sandstone); 0 turns the penalty off (smooth onset over 0.5 mm instead)"),
    p("impact_damping", "c_ind", "N s/m", Range::NonNegative, "0", "Shao's impact damping (study 001 eq. 8: numerical stabilisation only)"),
    p("breakout", "", "-", Range::Word(&["strip", "evans"]), "", "groove section: default strip with the pick-force formula (its t_d is in its coefficients), evans (breakout planes) with Shao's model"),
    p(
        "breakout_angle",
        "psi",
        "deg",
        Range::Open(0.0, 90.0),
        "60",
        "Evans breakout angle from the face normal: study 001 section 3.2.3; measured from the normal (assumption: the study does not say), so that breakout planes of neighbouring lines meet at the face for s / d = 2 tan 60, the optimum spacing ratio reported for conical picks",
    ),
    p("tip_width", "w", "m", Range::NonNegative, "0", "width of the pick tip at the groove bottom: 0 is a conical point's V (Evans' point-attack chip); a worn or chisel tip can be given"),
    p("rock_origin", "", "m", Range::Vector(2), "", "y z of the rock grid's corner in the rock frame"),
    p("rock_size", "", "m", Range::Vector(2), "", "y z extent of the rock grid"),
    p("rock_cell", "c", "m", Range::Positive, "t_d / 8", "rock grid cell size; the default keeps the carved strips' widths within 12.5 % (rock.rs)"),
    p("rock_ucs", "sigma_c", "Pa", Range::NonNegative, "0", "uniaxial compressive strength (recorded with the model; 0: not given)"),
    p("rock_uts", "sigma_t", "Pa", Range::NonNegative, "0", "uniaxial tensile strength (recorded; 0: not given)"),
    p("rock_modulus", "E", "Pa", Range::NonNegative, "0", "rock elastic modulus (recorded; 0: not given)"),
    p("rock_density", "rho", "kg/m^3", Range::NonNegative, "0", "rock density (recorded; 0: not given)"),
    p("layers", "", "-", Range::Text, "", "bands of another rock `z_from z_to p_k; ...` (m, m, Pa) in the rock frame"),
    p("rock_profile", "", "-", Range::Text, "", "the face's initial carved depth `z d; ...` (m, m, z increasing), e.g. the arc a drum left at the end of its slot"),
];

/// Rock properties (recorded with the model; the pick-force formula uses p_k).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rock {
    /// p_k, contact strength [Pa]
    pub pk: f64,
    /// sigma_c, sigma_t, uniaxial compressive and tensile strength [Pa] (0: not given)
    pub ucs: f64,
    /// sigma_t, uniaxial tensile strength [Pa] (0: not given)
    pub uts: f64,
    /// E, elastic modulus [Pa], rho, density [kg/m^3] (0: not given)
    pub modulus: f64,
    /// rho, density [kg/m^3] (0: not given)
    pub density: f64,
}

/// A band of another material between two heights of the rock frame's z (a coal seam, a rock
/// band), so that a cut crosses materials.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Band {
    /// z range in the rock frame [m]
    pub z_min: f64,
    /// upper end of the band [m]
    pub z_max: f64,
    /// p_k of the band [Pa]
    pub pk: f64,
}

/// v_cut, cutting speed below which the cutting resistance Z fades out [m/s]. Assumption: 1 mm/s,
/// far below cutting speeds (about 1 m/s), so that a stalled head (a torque-limited motor that
/// cannot turn it) is not driven backwards by a resistance whose direction needs a motion.
pub(crate) const V_CUT: f64 = 1e-3;

/// One pick in the head frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pick {
    /// a, axial position [m]
    pub axial: f64,
    /// r, tip radius [m]
    pub radius: f64,
    /// phi, position angle about the head axis from its x axis [rad]
    pub angle: f64,
    /// theta_a, attack angle [rad] (Shao's model)
    pub attack: f64,
    /// eps, tilt of the shank from radial towards +z [rad]
    pub tilt: f64,
    /// k_t, pick type coefficient of the pick-force formula, when this pick's type differs
    pub kt: Option<f64>,
}

/// `<flexcut:cutting_head>`: picks on the head marker against a carved rock face.
#[derive(Debug)]
pub(crate) struct CuttingHead {
    /// the element's name
    pub name: String,
    /// [head marker, rock marker]
    pub markers: [usize; 2],
    /// the picks in the head frame
    pub picks: Vec<Pick>,
    /// t_d, spacing between cutting lines [m]
    pub spacing: f64,
    /// the cutting-force plug-in
    pub model: Box<dyn CuttingModel>,
    /// rock grid: origin (y0, z0) [m], size (L_y, L_z) [m], cell [m]
    pub rock_origin: [f64; 2],
    /// (L_y, L_z) [m]
    pub rock_size: [f64; 2],
    /// cell size [m]
    pub rock_cell: f64,
    /// envelope radius [m]: the largest tip radius, also the longest chip looked for
    pub envelope: f64,
    /// the rock's properties
    pub rock: Rock,
    /// bands of other rock across z
    pub bands: Vec<Band>,
    /// the groove section the picks carve, and with it whether the plug-in sees the
    /// effective depth of cut (study 001 eq. 6) or the measured chip (see rock.rs)
    pub groove: Groove,
    /// the face as a previous pass left it: rock-frame heights z [m] (increasing) and the
    /// removed depth there [m], piecewise linear in z, uniform in y (empty: a flat face)
    pub profile: (Vec<f64>, Vec<f64>),
}

/// Per-pick result of one evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PickState {
    /// the pick cuts (h > 0)
    pub engaged: bool,
    /// h, chip thickness measured along the shank on the carved rock [m]
    pub h: f64,
    /// doc_eff, the depth of cut the plug-in sees [m]: h A_eff / A_theo with Evans
    /// grooves (study 001 eq. 6), else h
    pub h_eff: f64,
    /// Z, cutting resistance [N]
    pub z: f64,
    /// Y, normal force [N]
    pub y: f64,
    /// X, lateral force [N]
    pub x: f64,
    /// force on the pick [N] and its tip (world) [m], tip velocity relative to the rock [m/s]
    pub force: V3,
    /// tip position (world) [m]
    pub tip: V3,
    /// tip velocity relative to the rock [m/s]
    pub velocity: V3,
}

fn numbers(text: &str) -> Option<Vec<f64>> {
    text.split(|c: char| c == ',' || c.is_whitespace()).filter(|s| !s.is_empty()).map(|s| s.parse::<f64>().ok().filter(|v| v.is_finite())).collect()
}

/// The factory of `<flexcut:cutting_head>` (its attributes: `PARAMS`).
pub(crate) fn build(a: &mut Attrs<'_>, name: String) -> Option<Box<dyn ForceElement>> {
    let head = a.marker_id("marker");
    let rock_marker = a.marker_id("rock");
    let spacing = a.req("spacing");
    let model_name = a.word("model");
    let model = model_name.and_then(|m| cutting_model(a, m));
    let groove = model_name.and_then(|m| groove(a, m, spacing?));
    let rock = rock(a);
    let bands = bands(a, &name);
    let radii = (a.num("radius"), a.num("radius_end"));
    let picks = picks(a, &name, spacing, radii);
    let (picks, spacing) = (picks?, spacing?);
    let envelope = envelope(a, &name, &picks, radii)?;
    let (origin, size, cell) = rock_grid(a, &name, spacing)?;
    let profile = profile(a, &name)?;
    Some(Box::new(CuttingHead { name, markers: [head?, rock_marker?], picks, spacing, model: model?, rock_origin: origin, rock_size: size, rock_cell: cell, envelope, rock: rock?, bands: bands?, groove: groove?, profile }))
}

/// The cutting-force plug-in `model` with its coefficients.
fn cutting_model(a: &mut Attrs<'_>, model: &str) -> Option<Box<dyn CuttingModel>> {
    if model == "shao" {
        let (k, c) = (a.num("impact_stiffness"), a.num("impact_damping"));
        let (k, c) = (k?, c?);
        return Some(Box::new(Shao { h_on: 5e-4, k_ind: (k > 0.0).then_some(k), c_ind: c }));
    }
    let [kt, ks, ky, s, c1, c2, c3] = ["kt", "ks", "ky", "blunt_area", "c1", "c2", "c3"].map(|k| a.num(k));
    Some(Box::new(PickFormula { kt: kt?, ks: ks?, ky: ky?, s: s?, c1: c1?, c2: c2?, c3: c3?, h_on: 1e-3 }))
}

/// The groove section: Evans breakout planes by default with Shao's model (study 001 section
/// 3.2.3), the t_d strip with the pick-force formula; either may be chosen.
fn groove(a: &mut Attrs<'_>, model: &str, spacing: f64) -> Option<Groove> {
    let kind = if a.has("breakout") {
        a.word("breakout")?
    } else if model == "shao" {
        "evans"
    } else {
        "strip"
    };
    let (psi, w) = (a.num("breakout_angle"), a.num("tip_width"));
    Some(match kind {
        "evans" => Groove::Breakout { half_bottom: 0.5 * w?, tan_psi: psi?.to_radians().tan(), spacing },
        _ => Groove::Strip { width: spacing },
    })
}

/// The rock: p_k drives the pick-force formula; the others are recorded with the model.
fn rock(a: &mut Attrs<'_>) -> Option<Rock> {
    let [pk, ucs, uts, modulus, density] = ["pk", "rock_ucs", "rock_uts", "rock_modulus", "rock_density"].map(|k| a.num(k));
    Some(Rock { pk: pk?, ucs: ucs?, uts: uts?, modulus: modulus?, density: density? })
}

/// `layers`: bands of another rock across the rock frame's z.
fn bands(a: &mut Attrs<'_>, name: &str) -> Option<Vec<Band>> {
    let mut bands = Vec::new();
    let Some(at) = a.spec.attrs.get("layers").cloned() else { return Some(bands) };
    let mut ok = true;
    for (k, row) in at.value.split(';').map(str::trim).filter(|r| !r.is_empty()).enumerate() {
        match numbers(row) {
            Some(v) if v.len() == 3 && v[1] > v[0] && v[2] > 0.0 => bands.push(Band { z_min: v[0], z_max: v[1], pk: v[2] }),
            _ => {
                a.problems.push(Problem::new(at.line, format!("cutting head '{name}': layer {} \"{row}\": expected z_from z_to (m, rock frame, z_to > z_from) and p_k (Pa, > 0)", k + 1)));
                ok = false;
            }
        }
    }
    ok.then_some(bands)
}

/// The picks: an explicit table, or generated on spiral lines.
fn picks(a: &mut Attrs<'_>, name: &str, spacing: Option<f64>, radii: (Option<f64>, Option<f64>)) -> Option<Vec<Pick>> {
    let (attack, tilt) = (a.num("attack"), a.num("tilt"));
    let (attack, tilt) = (attack?.to_radians(), tilt?.to_radians());
    match a.spec.attrs.get("picks").cloned() {
        Some(at) => pick_table(a, name, &at, attack, tilt),
        None => generated_picks(a, name, spacing, radii, attack, tilt),
    }
}

fn pick_table(a: &mut Attrs<'_>, name: &str, at: &flexcut_model::plugin::Attr, attack: f64, tilt: f64) -> Option<Vec<Pick>> {
    let mut out = Vec::new();
    let mut ok = true;
    for (k, row) in at.value.split(';').map(str::trim).filter(|r| !r.is_empty()).enumerate() {
        match numbers(row) {
            Some(v) if v.len() == 3 || v.len() == 5 || (v.len() == 6 && v[5] > 0.0) => {
                out.push(Pick { axial: v[0], radius: v[1], angle: v[2].to_radians(), attack: v.get(3).map(|x| x.to_radians()).unwrap_or(attack), tilt: v.get(4).map(|x| x.to_radians()).unwrap_or(tilt), kt: v.get(5).copied() })
            }
            _ => {
                a.problems
                    .push(Problem::new(at.line, format!("cutting head '{name}': pick {} \"{row}\": expected axial position (m), tip radius (m), position angle (deg) [, attack angle (deg), tilt (deg) [, pick type coefficient k_t > 0]]", k + 1)));
                ok = false;
            }
        }
    }
    if out.is_empty() && ok {
        a.problems.push(Problem::new(at.line, format!("cutting head '{name}': picks=\"\" lists no pick")));
        ok = false;
    }
    ok.then_some(out)
}

/// `lines` cutting lines t_d apart from a = 0, `starts` picks per line evenly around, each line
/// turned by `lead` from the previous one (spiral), tip radius linear from `radius` to
/// `radius_end` (a cone).
fn generated_picks(a: &mut Attrs<'_>, name: &str, spacing: Option<f64>, (r0, r_end): (Option<f64>, Option<f64>), attack: f64, tilt: f64) -> Option<Vec<Pick>> {
    let (lines, starts, lead) = (a.num("lines"), a.num("starts"), a.num("lead"));
    let Some(n) = lines else {
        if !a.has("lines") {
            a.problems.push(Problem::new(a.spec.line, format!("cutting head '{name}': give picks=\"a r phi; ...\" or lines=\"n\" (with radius and spacing) to generate them")));
        }
        return None;
    };
    let (starts, lead) = (starts? as usize, lead?.to_radians());
    // lines x starts picks are allocated (regression, tests/fuzz_readers.rs: lines =
    // 4294967296 asked for 15 GB)
    if n * starts as f64 > MAX_PICKS as f64 {
        a.problems.push(Problem::new(a.spec.line, format!("cutting head '{name}': lines x starts = {} picks; at most {MAX_PICKS} (the largest drums carry a few hundred)", n * starts as f64)));
        return None;
    }
    let (n, r0, td) = (n as usize, r0?, spacing?);
    let r1 = r_end.unwrap_or(r0);
    let mut out = Vec::with_capacity(n * starts);
    for j in 0..n {
        let f = if n > 1 { j as f64 / (n - 1) as f64 } else { 0.0 };
        for s in 0..starts {
            out.push(Pick { axial: j as f64 * td, radius: r0 + f * (r1 - r0), angle: j as f64 * lead + 2.0 * PI * s as f64 / starts as f64, attack, tilt, kt: None });
        }
    }
    Some(out)
}

/// The envelope radius of the pick tips, every pick inside the envelope.
fn envelope(a: &mut Attrs<'_>, name: &str, picks: &[Pick], (radius, r_end): (Option<f64>, Option<f64>)) -> Option<f64> {
    let length = a.num("length");
    let Some(radius) = radius else {
        if !a.has("radius") {
            a.problems.push(Problem::new(a.spec.line, format!("cutting head '{name}' needs radius=\"...\" (m): the envelope of the pick tips")));
        }
        return None;
    };
    let r_env = radius.max(r_end.unwrap_or(radius));
    let l_env = length.unwrap_or_else(|| picks.iter().map(|p| p.axial).fold(0.0, f64::max));
    for (k, p) in picks.iter().enumerate() {
        if p.radius <= 0.0 || p.radius > r_env * (1.0 + 1e-9) || p.axial < -1e-9 || p.axial > l_env * (1.0 + 1e-9) + 1e-12 {
            let line = a.line_of("picks");
            a.problems.push(Problem::new(line, format!("cutting head '{name}': pick {} at axial {} m, radius {} m lies outside the head envelope (radius 0..{r_env} m, axial 0..{l_env} m)", k + 1, p.axial, p.radius)));
            return None;
        }
    }
    Some(r_env)
}

/// The rock grid: origin and size in the rock frame's (y, z), the cell size.
fn rock_grid(a: &mut Attrs<'_>, name: &str, spacing: f64) -> Option<([f64; 2], [f64; 2], f64)> {
    let (origin, size) = (a.req_vector("rock_origin"), a.req_vector("rock_size"));
    // the computed default (the table says why)
    let cell = if a.has("rock_cell") { a.num("rock_cell")? } else { spacing / 8.0 };
    // Range::Vector(2): two numbers each
    let (origin, size) = (origin?, size?);
    let (origin, size) = ([origin[0], origin[1]], [size[0], size[1]]);
    if size[0] <= cell || size[1] <= cell {
        let line = a.line_of("rock_size");
        a.problems.push(Problem::new(line, format!("cutting head '{name}': rock_size must exceed rock_cell in both directions")));
        return None;
    }
    if (size[0] / cell) * (size[1] / cell) > 5e7 {
        let line = a.line_of("rock_cell");
        a.problems.push(Problem::new(line, format!("cutting head '{name}': the rock grid would have {:.0} cells; use a coarser rock_cell", (size[0] / cell) * (size[1] / cell))));
        return None;
    }
    Some((origin, size, cell))
}

/// `rock_profile`: the face's initial carved depth, so that a run can start in steady cutting
/// instead of with the drum's top edge touching a flat face.
fn profile(a: &mut Attrs<'_>, name: &str) -> Option<(Vec<f64>, Vec<f64>)> {
    let mut profile: (Vec<f64>, Vec<f64>) = (Vec::new(), Vec::new());
    let Some(at) = a.spec.attrs.get("rock_profile").cloned() else { return Some(profile) };
    for (k, row) in at.value.split(';').map(str::trim).filter(|r| !r.is_empty()).enumerate() {
        match numbers(row) {
            Some(v) if v.len() == 2 && v[1] >= 0.0 && profile.0.last().is_none_or(|&z| v[0] > z) => {
                profile.0.push(v[0]);
                profile.1.push(v[1]);
            }
            _ => {
                a.problems.push(Problem::new(at.line, format!("cutting head '{name}': rock_profile point {} \"{row}\": expected z (m, rock frame, increasing) and the removed depth there (m, >= 0)", k + 1)));
                return None;
            }
        }
    }
    if profile.0.len() < 2 {
        a.problems.push(Problem::new(at.line, format!("cutting head '{name}': rock_profile needs at least two points \"z d; z d\"")));
        return None;
    }
    Some(profile)
}

impl CuttingHead {
    /// The rock grid before any cut.
    pub(crate) fn intact_rock(&self) -> RockGrid {
        let mut g = RockGrid::new(self.rock_origin[0], self.rock_origin[1], self.rock_size[0], self.rock_size[1], self.rock_cell, self.picks.len());
        if !self.profile.0.is_empty() {
            g.set_profile(&self.profile.0, &self.profile.1);
        }
        g
    }

    /// The duration of one pass of a pick through the rock [s]: half a revolution of the head
    /// relative to the rock (a contact arc is shorter), unbounded for a head that does not
    /// turn (a pick in linear cutting never comes back).
    pub(crate) fn pass_time(&self, ctx: &ElementContext<'_>) -> f64 {
        let (mh, mr) = (&ctx.markers[0], &ctx.markers[1]);
        let w = (mh.angular_velocity - mr.angular_velocity).dot(&mh.rotation.column(2).into_owned()).abs();
        if w > 1e-6 { PI / w } else { f64::INFINITY }
    }

    /// Evaluates every pick against the rock grid.
    pub(crate) fn picks_state(&self, ctx: &ElementContext<'_>, grid: &RockGrid) -> Vec<PickState> {
        let (mh, mr) = (&ctx.markers[0], &ctx.markers[1]);
        let (rh, rr): (M3, M3) = (mh.rotation, mr.rotation);
        let axis = rh.column(2).into_owned();
        let mut out = Vec::with_capacity(self.picks.len());
        let pass = self.pass_time(ctx);
        for (k, pk) in self.picks.iter().enumerate() {
            let (c, s) = (pk.angle.cos(), pk.angle.sin());
            let q = V3::new(pk.radius * c, pk.radius * s, pk.axial);
            let tip = mh.position + rh * q;
            let e = rh * V3::new(pk.tilt.cos() * c, pk.tilt.cos() * s, pk.tilt.sin());
            let v_tip = mh.velocity + mh.angular_velocity.cross(&(tip - mh.position));
            let v_rock = mr.velocity + mr.angular_velocity.cross(&(tip - mr.position));
            let v = v_tip - v_rock;
            let tip_r = rr.transpose() * (tip - mr.position);
            let e_r = rr.transpose() * e;
            // the cutting motion: the velocity across the shank (its component along the shank
            // is penetration, not cutting)
            let vt = v - e * e.dot(&v);
            let speed = vt.norm();
            let t = if speed > 1e-9 { vt / speed } else { axis.cross(&e) };
            let h = grid.chip_thickness(&tip_r, &e_r, self.envelope, k, ctx.t, pass);
            let mut st = PickState { tip, velocity: v, h, h_eff: h, ..Default::default() };
            if h > 0.0 {
                if let Groove::Breakout { .. } = self.groove {
                    // the section across the cutting direction in the face plane (the head
                    // axis where the tip moves along the face normal only)
                    let vr = rr.transpose() * v;
                    let ar = rr.transpose() * axis;
                    let lat = if vr.y.hypot(vr.z) > 1e-9 { (-vr.z, vr.y) } else { (ar.y, ar.z) };
                    let n = lat.0.hypot(lat.1);
                    let lat = if n > 1e-12 { (lat.0 / n, lat.1 / n) } else { (0.0, 1.0) };
                    if let Some((a_eff, a_theo)) = grid.section_areas(&tip_r, lat, &self.groove, k, ctx.t, pass) {
                        st.h_eff = h * a_eff / a_theo;
                    }
                }
                let pk_here = self.bands.iter().find(|b| tip_r.z >= b.z_min && tip_r.z < b.z_max).map(|b| b.pk).unwrap_or(self.rock.pk);
                let f = self.model.forces(&PickInput { h: st.h_eff, spacing: self.spacing, speed, attack: pk.attack, pk: pk_here, kt: pk.kt, approach: v.dot(&e), indentation: h });
                let n = e - t * t.dot(&e);
                let n = if n.norm() > 1e-12 { n.normalize() } else { e };
                let lateral = (v.dot(&axis) / 1e-3).tanh();
                // a chip forms only while the pick moves: the cutting resistance fades out
                // below V_CUT (a stalled head is held, not pushed backwards, by the rock)
                let moving = (speed / V_CUT).tanh();
                st.engaged = f.z > 0.0 || f.y > 0.0;
                st.z = f.z * moving;
                st.y = f.y;
                st.x = f.x;
                st.force = -t * st.z - n * f.y - axis * (f.x * lateral);
            }
            out.push(st);
        }
        out
    }
}

impl ForceElement for CuttingHead {
    fn type_name(&self) -> &'static str {
        "cutting_head"
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn markers(&self) -> &[usize] {
        &self.markers
    }
    fn channels(&self) -> Vec<String> {
        let mut c: Vec<String> = ["fx [N]", "fy [N]", "fz [N]", "tx [N m]", "ty [N m]", "tz [N m]", "cutting_torque [N m]", "speed [rad/s]", "power [W]", "engaged [-]", "removed_volume [m^3]", "specific_energy [J/m^3]", "load_variation [-]"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for i in 0..self.picks.len() {
            for q in ["engaged [-]", "h [m]", "h_eff [m]", "Z [N]", "Y [N]", "X [N]"] {
                c.push(format!("p{}.{q}", i + 1));
            }
        }
        c
    }
    fn new_history(&self) -> Option<Box<dyn ElementHistory>> {
        Some(Box::new(self.intact_rock()))
    }
    fn restore_history(&self, bytes: &[u8]) -> Result<Box<dyn ElementHistory>, String> {
        RockGrid::from_bytes(bytes, &self.intact_rock()).map(|g| Box::new(g) as Box<dyn ElementHistory>).map_err(|e| format!("cutting head '{}': {e}", self.name))
    }
    fn evaluate(&self, ctx: &ElementContext<'_>, out: &mut ElementOutput) {
        let Some(grid) = ctx.history.and_then(|h| h.as_any().downcast_ref::<RockGrid>()) else {
            // evaluated outside a run (no history): an intact face
            return self.write(ctx, &self.intact_rock(), out);
        };
        self.write(ctx, grid, out);
    }
    fn draw(&self, ctx: &ElementContext<'_>, out: &ElementOutput, scene: &mut flexcut_model::Scene) {
        let intact;
        let grid = match ctx.history.and_then(|h| h.as_any().downcast_ref::<RockGrid>()) {
            Some(g) => g,
            None => {
                intact = self.intact_rock();
                &intact
            }
        };
        let states = self.picks_state(ctx, grid);
        scene.push("picks", "chip thickness [m]", Shape::Points { positions: states.iter().map(|s| arr(&s.tip)).collect(), radius: 0.008, values: states.iter().map(|s| s.h).collect() });
        let engaged: Vec<&PickState> = states.iter().filter(|s| s.engaged).collect();
        scene.push("pick_forces", "force on the pick [N]", Shape::Forces { origins: engaged.iter().map(|s| arr(&s.tip)).collect(), forces: engaged.iter().map(|s| arr(&s.force)).collect() });
        // the resultant of the pick forces on the head, at the head's marker
        scene.push("resultant", "cutting head resultant [N]", Shape::Forces { origins: vec![arr(&ctx.markers[0].position)], forces: vec![arr(&out.forces[0])] });
        let (vertices, triangles, values) = grid.surface_mesh(&ctx.markers[1].position, &ctx.markers[1].rotation, ROCK_MESH_MAX);
        scene.push("rock", "removed depth [m]", Shape::Mesh { vertices, triangles, values });
    }
    fn commit(&self, ctx: &ElementContext<'_>, history: &mut dyn ElementHistory) {
        let Some(grid) = history.as_any_mut().downcast_mut::<RockGrid>() else { return };
        let states = self.picks_state(ctx, grid);
        let power: f64 = -states.iter().map(|s| s.force.dot(&s.velocity)).sum::<f64>();
        if let Some(t0) = grid.last_t {
            grid.work += power * (ctx.t - t0).max(0.0);
        }
        grid.last_t = Some(ctx.t);
        let load = states.iter().fold(V3::zeros(), |f, s| f + s.force).norm();
        grid.load_sum += load;
        grid.load_sq += load * load;
        grid.load_n += 1;
        let mr = &ctx.markers[1];
        let pass = self.pass_time(ctx);
        for (k, s) in states.iter().enumerate() {
            let tip_r = mr.rotation.transpose() * (s.tip - mr.position);
            if let Some(prev) = grid.last_tips[k] {
                if grid.inside_depth(&tip_r) > 0.0 || grid.inside_depth(&prev) > 0.0 {
                    grid.carve(&prev, &tip_r, &self.groove, k, ctx.t, pass);
                }
            }
            grid.last_tips[k] = Some(tip_r);
        }
    }
}

impl CuttingHead {
    fn write(&self, ctx: &ElementContext<'_>, grid: &RockGrid, out: &mut ElementOutput) {
        let states = self.picks_state(ctx, grid);
        let (mh, mr) = (&ctx.markers[0], &ctx.markers[1]);
        let axis = mh.rotation.column(2).into_owned();
        let mut f = V3::zeros();
        let mut m = V3::zeros();
        let mut power = 0.0;
        let mut engaged = 0.0;
        for (k, s) in states.iter().enumerate() {
            f += s.force;
            m += (s.tip - mh.position).cross(&s.force);
            power -= s.force.dot(&s.velocity);
            if s.engaged {
                engaged += 1.0;
            }
            let o = 13 + 6 * k;
            out.channels[o..o + 6].copy_from_slice(&[if s.engaged { 1.0 } else { 0.0 }, s.h, s.h_eff, s.z, s.y, s.x]);
        }
        out.forces[0] = f;
        out.torques[0] = m;
        out.forces[1] = -f;
        out.torques[1] = -m - (mh.position - mr.position).cross(&f);
        let omega = (mh.angular_velocity - mr.angular_velocity).dot(&axis);
        out.channels[..13].copy_from_slice(&[f.x, f.y, f.z, m.x, m.y, m.z, -m.dot(&axis), omega, power, engaged, grid.removed, if grid.removed > 0.0 { grid.work / grid.removed } else { 0.0 }, grid.load_variation()]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::forces::PickFormula;
    use flexcut_model::MarkerState;

    /// The general rotation of a pick's (Z, Y) into the head frame reduces to study 000's sums
    /// (study 000 eqs 17-19, study 002 eqs 4-12; docs/references.md): for a pick at position angle phi and surface inclination eps,
    /// turning about +z, F_z(000) = Z sin phi - Y cos phi cos eps is our head-frame x component
    /// and F_y(000) = Z cos phi + Y sin phi cos eps our -y component (000 counts y the other way),
    /// and Y sin eps pushes along -z.
    #[test]
    fn pick_force_rotation_reduces_to_study_000_sums() {
        let (phi, eps, r) = (150f64.to_radians(), 10f64.to_radians(), 0.2);
        let head = CuttingHead {
            name: "h".into(),
            markers: [0, 1],
            picks: vec![Pick { axial: 0.0, radius: r, angle: phi, attack: 0.8, tilt: eps, kt: None }],
            spacing: 0.03,
            model: Box::new(PickFormula { kt: 1.5, ks: 1.98, ky: 0.63, s: 20e-6, c1: 1.0, c2: 0.1, c3: 0.2, h_on: 1e-3 }),
            rock_origin: [-1.0, -1.0],
            rock_size: [2.0, 2.0],
            rock_cell: 0.002,
            profile: (vec![], vec![]),
            envelope: r,
            rock: Rock { pk: 485e6, ucs: 0.0, uts: 0.0, modulus: 0.0, density: 0.0 },
            bands: vec![],
            groove: Groove::Strip { width: 0.03 },
        };
        // the head centre so that the tip is 10 mm inside the rock (x < 0)
        let xc = -0.01 - r * phi.cos();
        let ms = [
            MarkerState { position: V3::new(xc, 0.0, 0.0), rotation: M3::identity(), velocity: V3::zeros(), angular_velocity: V3::new(0.0, 0.0, 1.0) },
            MarkerState { position: V3::zeros(), rotation: M3::identity(), velocity: V3::zeros(), angular_velocity: V3::zeros() },
        ];
        let ctx = ElementContext { t: 0.0, markers: &ms, states: &[], statics: false, history: None };
        let grid = RockGrid::new(-1.0, -1.0, 2.0, 2.0, 0.002, 1);
        let s = head.picks_state(&ctx, &grid)[0];
        assert!(s.engaged && s.z > 0.0 && s.y > 0.0, "{s:?}");
        let (z, y) = (s.z, s.y);
        let want = V3::new(z * phi.sin() - y * phi.cos() * eps.cos(), -(z * phi.cos() + y * phi.sin() * eps.cos()), -y * eps.sin());
        assert!((s.force - want).norm() < 1e-9 * want.norm(), "{:?} vs {want:?}", s.force);
    }
}
