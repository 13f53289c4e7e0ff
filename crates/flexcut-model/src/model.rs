//! The immutable, validated machine model.

use std::path::PathBuf;

use crate::flexible::FlexData;
use crate::geom::{M3, Pose, V3};
use crate::plugin::ForceElement;

/// A body of the model (the ground is not one: it is `BodyRef::Ground`).
#[derive(Debug, Clone)]
pub struct Body {
    pub name: String,
    pub kind: BodyKind,
    /// initial world pose of the body frame (link frame for rigid bodies, super-element
    /// frame for flexible ones)
    pub initial: Pose,
    /// pose of the URDF link frame in the body frame (identity for rigid bodies)
    pub link_in_body: Pose,
    /// URDF visuals (geometry in the link frame), kept for recordings
    pub visuals: Vec<Visual>,
    pub line: usize,
}

#[derive(Debug, Clone)]
pub enum BodyKind {
    Rigid {
        /// m [kg]
        mass: f64,
        /// m c, first moment about the body frame origin [kg m]
        first_moment: V3,
        /// J_O, inertia about the body frame origin, body axes [kg m^2]
        inertia: M3,
    },
    Flexible(Box<FlexData>),
}

impl Body {
    /// number of modal coordinates (0 for rigid bodies)
    pub fn n_modes(&self) -> usize {
        match &self.kind {
            BodyKind::Rigid { .. } => 0,
            BodyKind::Flexible(f) => f.n,
        }
    }
    pub fn mass(&self) -> f64 {
        match &self.kind {
            BodyKind::Rigid { mass, .. } => *mass,
            BodyKind::Flexible(f) => f.mass,
        }
    }
    pub fn flex(&self) -> Option<&FlexData> {
        match &self.kind {
            BodyKind::Flexible(f) => Some(f),
            _ => None,
        }
    }
}

/// URDF visual geometry, in the link frame.
#[derive(Debug, Clone)]
pub struct Visual {
    pub origin: Pose,
    pub geometry: Geometry,
}

#[derive(Debug, Clone)]
pub enum Geometry {
    Box { size: [f64; 3] },
    Cylinder { radius: f64, length: f64 },
    Sphere { radius: f64 },
    Mesh { file: PathBuf, scale: [f64; 3] },
}

/// The ground or a body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyRef {
    Ground,
    Body(usize),
}

/// A frame attached to a body (or the ground).
#[derive(Debug, Clone)]
pub struct Marker {
    pub name: String,
    pub body: BodyRef,
    /// pose in the body frame; for a flexible body on an interface node, the position is the
    /// node's (undeformed) position
    pub local: Pose,
    /// interface node of a flexible body the marker follows (translation and rotation)
    pub interface: Option<usize>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    Fixed,
    Revolute,
    Prismatic,
    Cylindrical,
    Spherical,
    Universal,
    Planar,
    Floating,
}

impl JointKind {
    pub fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "fixed" => JointKind::Fixed,
            "revolute" | "continuous" => JointKind::Revolute,
            "prismatic" => JointKind::Prismatic,
            "cylindrical" => JointKind::Cylindrical,
            "spherical" => JointKind::Spherical,
            "universal" => JointKind::Universal,
            "planar" => JointKind::Planar,
            "floating" => JointKind::Floating,
            _ => return None,
        })
    }
    /// Whether the joint has a rotation (about z of marker i) that a driver can prescribe.
    pub fn rotates(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Cylindrical)
    }
    pub fn translates(self) -> bool {
        matches!(self, JointKind::Prismatic | JointKind::Cylindrical)
    }
}

/// Prescribed joint motion: the joint coordinate (angle [rad] or displacement [m]) as a
/// function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Driver {
    /// theta(t) = initial + speed t
    ConstantSpeed { initial: f64, speed: f64 },
    /// speed rising smoothly (cubic smoothstep) from 0 to `speed` over `ramp_time` [s]
    Ramp { initial: f64, speed: f64, ramp_time: f64 },
    /// piecewise linear through (times [s], values)
    Table { times: Vec<f64>, values: Vec<f64> },
}

impl Driver {
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Driver::ConstantSpeed { initial, speed } => initial + speed * t,
            Driver::Ramp { initial, speed, ramp_time } => {
                let tr = *ramp_time;
                if t <= 0.0 {
                    *initial
                } else if t < tr {
                    // integral of speed * (3 s^2 - 2 s^3), s = t / tr
                    let s = t / tr;
                    initial + speed * tr * (s.powi(3) - 0.5 * s.powi(4))
                } else {
                    initial + speed * (0.5 * tr + (t - tr))
                }
            }
            Driver::Table { times, values } => interp_clamped(times, values, t),
        }
    }
}

/// The piecewise-linear function through (xs[k], ys[k]) at x, constant beyond its ends; xs
/// increasing, at least one point (driver tables, initial rock profiles).
pub fn interp_clamped(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    for k in 1..xs.len() {
        if x <= xs[k] {
            let w = (x - xs[k - 1]) / (xs[k] - xs[k - 1]);
            return ys[k - 1] + w * (ys[k] - ys[k - 1]);
        }
    }
    *ys.last().unwrap()
}

#[derive(Debug, Clone)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// marker on the parent side; its z-axis is the joint axis
    pub marker_i: usize,
    /// marker on the child side
    pub marker_j: usize,
    pub driver: Option<Driver>,
    /// URDF limits (lower, upper) [rad or m]; reported when exceeded
    pub limits: Option<(f64, f64)>,
    /// initial joint coordinate and rate (URDF joints)
    pub initial_position: f64,
    pub initial_velocity: f64,
    /// true for URDF tree joints, false for loop-closing joints
    pub tree: bool,
    pub line: usize,
}

/// A unilateral support: marker point may not go below the plane n . p = offset.
#[derive(Debug, Clone)]
pub struct Support {
    pub name: String,
    pub marker: usize,
    pub normal: V3,
    pub offset: f64,
    /// penalty stiffness used in dynamics [N/m]
    pub stiffness: f64,
    /// penalty damping used in dynamics [N s/m]
    pub damping: f64,
}

/// Integrator and output settings (`<flexcut:solver>`).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSettings {
    /// rho_inf, spectral radius at infinite frequency of generalized-alpha [0, 1];
    /// default 0.8 (assumption: mild damping of unresolved high-frequency modes)
    pub rho_inf: f64,
    /// h, time step [s]; default 1e-3
    pub step: f64,
    /// duration of a simulation [s]; default 1
    pub duration: f64,
    pub adaptive: bool,
    /// relative and absolute tolerance of the local error (adaptive) [-], [m or rad]
    pub rtol: f64,
    pub atol: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Newton convergence: scaled increment norm [-]
    pub newton_tol: f64,
    pub max_newton: usize,
    /// output interval [s]; None: every step
    pub output_interval: Option<f64>,
    /// start a simulation from static equilibrium (default) or from the assembled
    /// initial configuration
    pub start_from_equilibrium: bool,
    /// load steps of the static solution
    pub load_steps: usize,
}

impl Default for SolverSettings {
    /// The defaults of the parameter table (`params::SOLVER`, where each is declared with its
    /// reason).
    fn default() -> Self {
        crate::params::solver_defaults()
    }
}

/// What a sensor records.
#[derive(Debug, Clone)]
pub enum SensorKind {
    /// marker position, velocity or acceleration (world) [m, m/s, m/s^2]
    Marker { marker: usize, quantity: Quantity },
    /// joint coordinate and rate [rad or m], [rad/s or m/s]
    Joint { joint: usize },
    /// force [N] and torque [N m] the joint applies to its child marker, in world axes or
    /// (joint_frame) in the axes of the joint's parent marker
    Reaction { joint: usize, joint_frame: bool },
    /// a force element's channels
    Element { element: usize },
    /// modal coordinates of a flexible body [-]
    Modal { body: usize },
    /// nodal stress (6 components and von Mises) of output nodes of a flexible body [Pa]
    Stress { body: usize, nodes: Vec<usize>, ids: Vec<i64> },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Position,
    Velocity,
    Acceleration,
}

#[derive(Debug, Clone)]
pub struct Sensor {
    pub name: String,
    pub kind: SensorKind,
}

/// The machine.
#[derive(Debug)]
pub struct Model {
    pub name: String,
    pub source: PathBuf,
    pub bodies: Vec<Body>,
    pub markers: Vec<Marker>,
    pub joints: Vec<Joint>,
    pub elements: Vec<Box<dyn ForceElement>>,
    pub supports: Vec<Support>,
    /// g [m/s^2], default (0, 0, -9.81) (z up, as in URDF/ROS)
    pub gravity: V3,
    pub solver: SolverSettings,
    pub sensors: Vec<Sensor>,
    pub warnings: Vec<String>,
}

impl Model {
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    pub fn marker_index(&self, name: &str) -> Option<usize> {
        self.markers.iter().position(|m| m.name == name)
    }
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }
    pub fn element_index(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name() == name)
    }
    pub fn n_modal(&self) -> usize {
        self.bodies.iter().map(|b| b.n_modes()).sum()
    }
}
