//! flexcut-dynamics: the multibody engine. Rigid bodies and Craig–Bampton flexible bodies in
//! the floating frame of reference, joints as index-3 constraints, Lie-group generalized-alpha
//! integration, static equilibrium (with unilateral supports as a QP), linearisation, system
//! modes and frequency responses. Reads only `flexcut_model::Model`.

mod body_tangent;
pub mod checkpoint;
mod dense;
mod energy;
pub mod initial;
mod integrate;
pub mod linear;
mod record;
pub mod simulate;
pub mod state;
pub mod statics;
pub mod system;
mod tangent;

pub use checkpoint::{Checkpoint, CheckpointError, Cursor};
pub use energy::{Energy, EnergySummary};
pub use integrate::{Alpha, Integrator, Observer, Plan, StepError, StepReport, run, run_planned};
pub use record::{ChannelSource, Recorder};
pub use simulate::{SimulateError, simulate};
pub use state::{Interval, State, Stats, Workspace, element_scenes};
pub use system::{Layout, Positions, System, What};
