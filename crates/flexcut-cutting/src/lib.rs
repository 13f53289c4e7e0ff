//! flexcut-cutting: cutting heads and drums as force elements. Pick tips follow the actual
//! (vibrating) motion of the head marker; a depth grid on the rock face is carved as picks
//! pass (an element history, committed after accepted steps); a cutting-force plug-in turns
//! each engaged pick's chip thickness into forces.

pub mod forces;
mod head;
mod rock;

use flexcut_model::Registry;

/// Registers `<flexcut:cutting_head>`.
pub fn register(r: &mut Registry) {
    r.register("cutting_head", head::PARAMS, head::build);
}
