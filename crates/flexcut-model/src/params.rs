//! Parameters declared once: name, symbol, unit, range, default and the source of the default.
//! The tables drive parsing and validation (`solver_settings` in load/elements.rs, `Attrs` for
//! the plug-ins), the attributes an element allows, the defaults of `SolverSettings` and of the
//! built-in elements, the error messages, and the generated parameter reference
//! (`reference_markdown`, docs/parameters.md).

use crate::model::SolverSettings;

/// What values a parameter takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// a finite number > 0
    Positive,
    /// a finite number >= 0
    NonNegative,
    /// any finite number
    Real,
    /// a finite number in [lo, hi]
    Closed(f64, f64),
    /// a finite number in [lo, hi)
    ClosedOpen(f64, f64),
    /// a finite number in (lo, hi)
    Open(f64, f64),
    /// an integer > 0
    Count,
    /// an integer in [lo, hi]
    Integer(u64, u64),
    /// one of these words
    Word(&'static [&'static str]),
    /// the name of a `<flexcut:marker>` (or a joint's marker `<joint>.parent` / `.child`)
    Marker,
    /// marker names, space- or comma-separated
    Markers,
    /// a name (of this element, or of a link, joint, element or interface node it refers to)
    Name,
    /// a file path, relative to the model file's directory
    File,
    /// `n` numbers separated by spaces
    Vector(usize),
    /// a list of numbers separated by spaces or commas
    List,
    /// text in the format the meaning describes
    Text,
}

impl Range {
    /// Whether the value is a single number (or a word standing for its index).
    fn is_scalar(&self) -> bool {
        !matches!(self, Range::Marker | Range::Markers | Range::Name | Range::File | Range::Vector(_) | Range::List | Range::Text)
    }
}

/// One attribute of an extension element.
#[derive(Debug, Clone, Copy)]
pub struct Param {
    /// the attribute, e.g. `step`
    pub name: &'static str,
    /// its symbol in the equations, e.g. `h`
    pub symbol: &'static str,
    /// unit of the value as written in the file (SI, or `deg` for angles a file gives in
    /// degrees), `-` for none
    pub unit: &'static str,
    /// the values it takes
    pub range: Range,
    /// the default as written in a file; empty: none (the attribute is required, or its
    /// absence decides a mode); text that is not a value (`t_d / 8`) describes a computed default
    pub default: &'static str,
    /// what it is, and why the default is what it is
    pub doc: &'static str,
}

/// A short constructor for the tables: `p(name, symbol, unit, range, default, doc)`.
pub const fn p(name: &'static str, symbol: &'static str, unit: &'static str, range: Range, default: &'static str, doc: &'static str) -> Param {
    Param { name, symbol, unit, range, default, doc }
}

impl Param {
    /// What the parameter expects, for error messages and the reference.
    pub fn expected(&self) -> String {
        let unit = if self.unit == "-" { String::new() } else { format!(" {}", self.unit) };
        match self.range {
            Range::Positive => format!("a number > 0{unit}"),
            Range::NonNegative => format!("a number >= 0{unit}"),
            Range::Real => format!("a number{}", if unit.is_empty() { String::new() } else { format!(" in{unit}") }),
            Range::Closed(lo, hi) => format!("a number in [{lo}, {hi}]{unit}"),
            Range::ClosedOpen(lo, hi) => format!("a number in [{lo}, {hi}){unit}"),
            Range::Open(lo, hi) => format!("a number in ({lo}, {hi}){unit}"),
            Range::Count => "a whole number > 0".into(),
            Range::Integer(lo, hi) => format!("a whole number from {lo} to {hi}"),
            Range::Word(w) => w.join(" or "),
            Range::Marker => "a marker name".into(),
            Range::Markers => "marker names".into(),
            Range::Name => "a name".into(),
            Range::File => "a file path".into(),
            Range::Vector(n) => format!("{n} numbers{}", if unit.is_empty() { String::new() } else { format!(" in{unit}") }),
            Range::List => format!("a list of numbers{}", if unit.is_empty() { String::new() } else { format!(" in{unit}") }),
            Range::Text => "text".into(),
        }
    }

    /// The value `v` checked against the range: the number (words: their index). Only for
    /// scalar ranges; the others are read by their element.
    pub fn parse(&self, v: &str) -> Result<f64, String> {
        let v = v.trim();
        let num = || v.parse::<f64>().ok().filter(|x| x.is_finite());
        let ok = match self.range {
            Range::Positive => num().filter(|x| *x > 0.0),
            Range::NonNegative => num().filter(|x| *x >= 0.0),
            Range::Real => num(),
            Range::Closed(lo, hi) => num().filter(|x| (lo..=hi).contains(x)),
            Range::ClosedOpen(lo, hi) => num().filter(|x| (lo..hi).contains(x)),
            Range::Open(lo, hi) => num().filter(|x| *x > lo && *x < hi),
            Range::Count => v.parse::<usize>().ok().filter(|k| *k > 0).map(|k| k as f64),
            Range::Integer(lo, hi) => v.parse::<u64>().ok().filter(|k| (lo..=hi).contains(k)).map(|k| k as f64),
            Range::Word(w) => w.iter().position(|x| *x == v).map(|i| i as f64),
            _ => None,
        };
        ok.ok_or_else(|| format!("{}=\"{v}\": expected {}", self.name, self.expected()))
    }

    /// The default as a value: None when there is none or it is computed (`t_d / 8`).
    pub fn default_value(&self) -> Option<f64> {
        if !self.range.is_scalar() || self.default.is_empty() {
            return None;
        }
        if self.default == "inf" {
            return Some(f64::INFINITY);
        }
        self.parse(self.default).ok()
    }
}

/// The parameter `name` of `table`.
pub fn find<'t>(table: &'t [Param], name: &str) -> Option<&'t Param> {
    table.iter().find(|p| p.name == name)
}

/// `<flexcut:solver>`: the integrator and the static solution.
pub const SOLVER: &[Param] = &[
    Param { name: "step", symbol: "h", unit: "s", range: Range::Positive, default: "1e-3", doc: "time step (the first of an adaptive run); the default takes 5 steps per period of a 200 Hz mode" },
    Param { name: "duration", symbol: "T", unit: "s", range: Range::Positive, default: "1", doc: "simulated time of `simulate`" },
    Param {
        name: "rho_inf",
        symbol: "rho_inf",
        unit: "-",
        range: Range::Closed(0.0, 1.0),
        default: "0.8",
        doc: "spectral radius of generalized-alpha at infinite frequency (Chung & Hulbert 1993); 0.8 damps unresolved high-frequency modes mildly, 1 is the trapezoidal rule",
    },
    Param { name: "adaptive", symbol: "", unit: "-", range: Range::Word(&["false", "true"]), default: "false", doc: "step size from the local error estimate (Geradin & Cardona 2001, 11.2) instead of fixed steps" },
    Param { name: "rtol", symbol: "", unit: "-", range: Range::Positive, default: "1e-4", doc: "relative tolerance of the local error (adaptive)" },
    Param { name: "atol", symbol: "", unit: "m or rad", range: Range::Positive, default: "1e-6", doc: "absolute tolerance of the local error (adaptive)" },
    Param { name: "min_step", symbol: "h_min", unit: "s", range: Range::Positive, default: "1e-9", doc: "smallest step a failing step may be halved to before the run stops" },
    Param { name: "max_step", symbol: "h_max", unit: "s", range: Range::Positive, default: "inf", doc: "largest step (adaptive)" },
    Param { name: "newton_tol", symbol: "", unit: "-", range: Range::Positive, default: "1e-8", doc: "Newton convergence: position increment relative to the step's motion" },
    Param { name: "max_newton", symbol: "", unit: "-", range: Range::Count, default: "12", doc: "Newton iterations before a step is halved" },
    Param { name: "output_rate", symbol: "f_out", unit: "Hz", range: Range::Positive, default: "", doc: "output samples per second, independent of the step (default: every step)" },
    Param { name: "start", symbol: "", unit: "-", range: Range::Word(&["equilibrium", "assembly"]), default: "equilibrium", doc: "start a simulation from the static equilibrium or from the assembled initial configuration" },
    Param { name: "load_steps", symbol: "", unit: "-", range: Range::Count, default: "1", doc: "load steps of the static solution (more for strongly nonlinear supports)" },
];

/// `<flexcut:gravity>`: the acceleration of gravity.
pub const GRAVITY: &[Param] = &[p("xyz", "g", "m/s^2", Range::Vector(3), "0 0 -9.81", "gravity in the world frame; without the element 9.81 m/s^2 along -z")];

/// `<flexcut:flexible>`: a URDF link made flexible by a super-element.
pub const FLEXIBLE: &[Param] = &[
    p("link", "", "-", Range::Name, "", "the URDF link (without <inertial>: mass and inertia come from the super-element)"),
    p("file", "", "-", Range::File, "", "the super-element (.fxb) made by `flexcut reduce`"),
    p("modes", "", "-", Range::Text, "all", "fixed-interface modes kept: a count, or `all`"),
    p("xyz", "", "m", Range::Vector(3), "0 0 0", "origin of the mesh frame in the link frame"),
    p("rpy", "", "rad", Range::Vector(3), "0 0 0", "orientation of the mesh frame in the link frame (roll, pitch, yaw)"),
    p("damping", "zeta", "-", Range::Text, "file", "modal damping ratio in [0, 10] for every kept mode, or `file`: the super-element's own damping"),
    p("rayleigh_alpha", "alpha", "1/s", Range::NonNegative, "", "mass-proportional Rayleigh damping C = alpha M + beta K (instead of `damping`); an absent one of the pair is 0"),
    p("rayleigh_beta", "beta", "s", Range::NonNegative, "", "stiffness-proportional Rayleigh damping (instead of `damping`)"),
    p(
        "geometric_stiffening",
        "",
        "-",
        Range::Word(&["auto", "true", "false"]),
        "auto",
        "stress stiffening under the body's own inertia loads (centrifugal, acceleration, gravity) from the super-element's kg_inertia (`reduce --geometric-stiffness`); auto: used when the file has it",
    ),
];

/// `<flexcut:attach>`: the interface nodes a URDF joint's ends sit on, on flexible links.
pub const ATTACH: &[Param] = &[
    p("joint", "", "-", Range::Name, "", "the URDF joint"),
    p("parent_interface", "", "-", Range::Name, "", "interface node of the parent link (flexible parent)"),
    p("child_interface", "", "-", Range::Name, "", "interface node of the child link (flexible child)"),
];

/// `<flexcut:marker>`: a point and frame on a body.
pub const MARKER: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the marker's name, unique"),
    p("link", "", "-", Range::Name, "", "the link it sits on (`world` for the ground)"),
    p("xyz", "", "m", Range::Vector(3), "0 0 0", "position in the link frame (on a flexible link with `interface`: the node's position is used)"),
    p("rpy", "", "rad", Range::Vector(3), "0 0 0", "orientation in the link frame (roll, pitch, yaw)"),
    p("interface", "", "-", Range::Name, "", "interface node of a flexible link the marker follows; without it (or node) the marker moves with the body frame only"),
    p(
        "node",
        "",
        "-",
        Range::Name,
        "",
        "mesh node id of an output node of a flexible link: the marker follows the node's translation through the mode shapes (a solid's node has no rotation: its axes turn with the body frame), for sensors, force elements and joints",
    ),
];

/// `<flexcut:joint>`: a joint between two markers (closes loops of the URDF tree).
pub const JOINT: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the joint's name, unique among all joints"),
    p(
        "type",
        "",
        "-",
        Range::Word(&["fixed", "revolute", "continuous", "prismatic", "cylindrical", "spherical", "universal", "planar", "floating"]),
        "",
        "the joint; axes are marker 1's z (revolute, prismatic, cylindrical), z1 and z2 (universal), normal z1 (planar)",
    ),
    p("marker1", "", "-", Range::Marker, "", "marker on the first body"),
    p("marker2", "", "-", Range::Marker, "", "marker on the second body"),
];

/// `<flexcut:driver>`: a joint coordinate prescribed over time.
pub const DRIVER: &[Param] = &[
    p("joint", "", "-", Range::Name, "", "the driven joint (revolute, prismatic, cylindrical, or floating: along its axis)"),
    p(
        "type",
        "",
        "-",
        Range::Word(&["constant_speed", "ramp", "spin_up", "table"]),
        "constant_speed",
        "q = q0 + v t; ramp: v reached smoothly (cubic) over ramp_time; spin_up: v (t/t_r - sin(2 pi t/t_r)/(2 pi)) over ramp_time (Kane, Ryan & Banerjee 1987); table: linear between (times, values)",
    ),
    p("speed", "v", "rad/s or m/s", Range::Real, "", "the joint speed (constant_speed, ramp, spin_up)"),
    p("initial", "q0", "rad or m", Range::Real, "0", "the coordinate at t = 0 (constant_speed, ramp, spin_up)"),
    p("ramp_time", "t_r", "s", Range::Positive, "", "time to reach the speed (ramp, spin_up)"),
    p("times", "t_k", "s", Range::List, "", "increasing times (table, at least two)"),
    p("values", "q_k", "rad or m", Range::List, "", "the coordinate at each time (table)"),
];

/// `<flexcut:initial>`: a URDF joint's coordinate and rate at the start, or a body's pose,
/// 6-DOF velocity and modal state.
pub const INITIAL: &[Param] = &[
    p("joint", "", "-", Range::Name, "", "the URDF joint (its coordinate and rate); or link=\"...\""),
    p("position", "q0", "rad or m", Range::Real, "0", "the joint coordinate at t = 0"),
    p("velocity", "qdot0", "rad/s or m/s", Range::Real, "0", "the joint rate at t = 0; the other rates follow from a minimum-energy solve of the constraints"),
    p("link", "", "-", Range::Name, "", "the body (URDF link) whose start is given: any of xyz, rpy, linear, angular, modes, modal_rates; or joint=\"...\""),
    p("xyz", "p_0", "m", Range::Vector(3), "", "the link frame's origin, world (default: from the URDF tree); its descendants in the tree move with it"),
    p("rpy", "", "rad", Range::Vector(3), "", "the link frame's roll, pitch, yaw, world (default: from the URDF tree)"),
    p("linear", "v_0", "m/s", Range::Vector(3), "", "velocity of the link frame's origin (default: from a minimum-kinetic-energy solve of the constraints)"),
    p("angular", "omega_0", "rad/s", Range::Vector(3), "", "the link's angular velocity (default: from a minimum-kinetic-energy solve of the constraints)"),
    p("frame", "", "-", Range::Word(&["world", "link"]), "world", "axes of linear and angular: the world's, or the link's own at the assembled start"),
    p(
        "modes",
        "q_k",
        "-",
        Range::List,
        "",
        "flexible link: modal coordinates q_1, q_2, ... of the body's elastic free-free modes, lowest first (`flexcut inspect` lists their frequencies after the six rigid-body ones; the modal sensor's q1, q2, ...), missing ones 0; needs <flexcut:solver start=\"assembly\"> (an equilibrium start would replace them)",
    ),
    p("modal_rates", "qdot_k", "1/s", Range::List, "", "flexible link: modal rates in the same order; missing ones 0 (the body starts moving rigidly) unless the constraints determine them"),
    p(
        "tolerance",
        "",
        "SI unit of each value",
        Range::Positive,
        "1e-6",
        "largest change the consistency projection may make to a given value (m, rad, m/s, rad/s, -, 1/s); the default takes a given start as exact, so a start the joints contradict is an error; a larger one lets the projection adjust it (the run's warnings say by how much)",
    ),
];

/// `<flexcut:sensor>`: an output channel.
pub const SENSOR: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the channel prefix, unique (`energy` is reserved)"),
    p("type", "", "-", Range::Word(&["marker", "joint", "reaction", "element", "modal", "stress", "node"]), "", "what is measured"),
    p("marker", "", "-", Range::Marker, "", "the marker (type marker)"),
    p(
        "quantity",
        "",
        "-",
        Range::Word(&["position", "velocity", "acceleration", "angular_velocity", "angular_acceleration", "displacement"]),
        "position",
        "of the marker, world frame (type marker): its point's position, velocity or acceleration, or its frame's angular velocity or acceleration (with the deformation's rotation at an interface of a flexible body); of the nodes, body axes (type node): their elastic displacement (default), velocity or acceleration",
    ),
    p("relative_to", "", "-", Range::Marker, "", "position in the axes of this marker, from its origin (type marker, quantity position): a deflection seen from a moving frame"),
    p("joint", "", "-", Range::Name, "", "the joint (types joint, reaction)"),
    p("element", "", "-", Range::Name, "", "the force element whose channels are written (type element)"),
    p("link", "", "-", Range::Name, "", "the flexible link (types modal, stress, node)"),
    p("nodes", "", "-", Range::List, "", "mesh node ids: with solid stress (type stress), output nodes of the super-element (type node)"),
    p("interface", "", "-", Range::Name, "", "type node: the deformation seen from this interface of the body (its translation and rotation taken out), e.g. a deflection from the support; default: from the body's floating frame"),
    p("frame", "", "-", Range::Word(&["world", "joint"]), "world", "axes of a reaction (type reaction)"),
];

/// `<flexcut:support>`: a unilateral support (penalty contact) at a marker.
pub const SUPPORT: &[Param] = &[
    p("name", "", "-", Range::Name, "", "the support's name"),
    p("marker", "", "-", Range::Marker, "", "the supported point"),
    p("normal", "n", "-", Range::Vector(3), "0 0 1", "direction the support pushes, world frame (normalised)"),
    p("offset", "", "m", Range::Real, "0", "the support plane n . p = offset (world frame): the marker's point may not go below it"),
    p("stiffness", "k", "N/m", Range::Positive, "", "penalty stiffness in dynamics"),
    p("damping", "c", "N s/m", Range::NonNegative, "0", "penalty damping while in contact"),
];

/// The built-in extension elements (read by the model reader itself) and their tables.
pub const BUILTIN: &[(&str, &[Param])] =
    &[("attach", ATTACH), ("driver", DRIVER), ("flexible", FLEXIBLE), ("gravity", GRAVITY), ("initial", INITIAL), ("joint", JOINT), ("marker", MARKER), ("sensor", SENSOR), ("solver", SOLVER), ("support", SUPPORT)];

/// The attribute names of a table.
pub fn names(table: &[Param]) -> Vec<&'static str> {
    table.iter().map(|p| p.name).collect()
}

/// The value of `name` in `table` as a number (its default; words: their index).
fn default_of(table: &[Param], name: &str) -> f64 {
    find(table, name).and_then(Param::default_value).expect("a SOLVER parameter with a default in its own range")
}

/// `SolverSettings` with every value at the table's default.
pub fn solver_defaults() -> SolverSettings {
    let d = |n: &str| default_of(SOLVER, n);
    SolverSettings {
        rho_inf: d("rho_inf"),
        step: d("step"),
        duration: d("duration"),
        adaptive: d("adaptive") == 1.0,
        rtol: d("rtol"),
        atol: d("atol"),
        min_step: d("min_step"),
        max_step: d("max_step"),
        newton_tol: d("newton_tol"),
        max_newton: d("max_newton") as usize,
        output_interval: None,
        start_from_equilibrium: d("start") == 0.0,
        load_steps: d("load_steps") as usize,
    }
}

/// Sets `name` of `s` to the checked value `x` (`Param::parse`).
pub fn set_solver(s: &mut SolverSettings, name: &str, x: f64) {
    match name {
        "step" => s.step = x,
        "duration" => s.duration = x,
        "rho_inf" => s.rho_inf = x,
        "adaptive" => s.adaptive = x == 1.0,
        "rtol" => s.rtol = x,
        "atol" => s.atol = x,
        "min_step" => s.min_step = x,
        "max_step" => s.max_step = x,
        "newton_tol" => s.newton_tol = x,
        "max_newton" => s.max_newton = x as usize,
        "output_rate" => s.output_interval = Some(1.0 / x),
        "start" => s.start_from_equilibrium = x == 0.0,
        "load_steps" => s.load_steps = x as usize,
        _ => unreachable!("every SOLVER parameter has a slot: {name}"),
    }
}

/// The parameter reference, as Markdown (docs/parameters.md is this text for the shipped
/// registry): every extension element, built-in and registered, with each attribute's symbol,
/// unit, values, default and meaning.
pub fn reference_markdown(registry: &crate::plugin::Registry) -> String {
    let mut s = String::from(
        "# Parameter reference\n\nGenerated from the parameter tables (`crates/flexcut-model/src/params.rs` for the built-in elements, each element's module for the registered force elements); `flexcut parameters` prints it and a test keeps this file equal to it. Units SI, angles a file gives in degrees marked `deg`. A default in words (`t_d / 8`) is computed from other attributes; `(none)`: the attribute is required, or its absence chooses a variant the meaning describes.\n",
    );
    let mut all: Vec<(&str, &[Param])> = BUILTIN.to_vec();
    all.extend(registry.types.iter().map(|(k, (_, t))| (*k, *t)));
    all.sort_by_key(|(k, _)| *k);
    for (element, table) in all {
        s.push_str(&format!("\n## `<flexcut:{element}>`\n\n| attribute | symbol | unit | values | default | meaning |\n|---|---|---|---|---|---|\n"));
        for p in table {
            let default = if p.default.is_empty() { "(none)" } else { p.default };
            s.push_str(&format!("| `{}` | {} | {} | {} | {} | {} |\n", p.name, p.symbol, p.unit, p.expected(), default, p.doc));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every table default is in its own range, and the defaults are what the engine uses.
    #[test]
    fn defaults_parse_and_are_the_settings_defaults() {
        let s = solver_defaults();
        assert_eq!((s.step, s.duration, s.rho_inf, s.max_newton, s.load_steps), (1e-3, 1.0, 0.8, 12, 1));
        assert!(s.start_from_equilibrium && !s.adaptive && s.max_step.is_infinite() && s.output_interval.is_none());
        assert!(SOLVER.iter().find(|p| p.name == "rho_inf").unwrap().parse("1.5").unwrap_err().contains("expected a number in [0, 1]"));
        assert!(SOLVER.iter().find(|p| p.name == "max_newton").unwrap().parse("2.5").is_err());
    }

    /// Every table's defaults lie in their own range, names are unique per element, and every
    /// numeric attribute has a unit.
    #[test]
    fn builtin_tables_are_consistent() {
        for (element, table) in BUILTIN {
            let mut names: Vec<&str> = table.iter().map(|p| p.name).collect();
            names.sort();
            names.dedup();
            assert_eq!(names.len(), table.len(), "<flexcut:{element}>: an attribute declared twice");
            for p in *table {
                if p.range.is_scalar() && !p.default.is_empty() && !matches!(p.range, Range::Word(_)) {
                    assert!(p.default_value().is_some(), "<flexcut:{element}> {}: default {} outside {:?}", p.name, p.default, p.range);
                }
                if let Range::Word(w) = p.range {
                    assert!(p.default.is_empty() || w.contains(&p.default), "<flexcut:{element}> {}: default {} not one of its words", p.name, p.default);
                }
                assert!(!p.unit.is_empty() && !p.doc.is_empty(), "<flexcut:{element}> {}: unit and meaning", p.name);
            }
        }
    }
}
