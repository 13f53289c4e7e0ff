//! The default layout (blueprint) of a recording, logged through the blueprint archetypes
//! themselves: the SDK's builder API (`rerun::blueprint::Spatial3DView`) cannot set a view's
//! camera, and a camera framed on the machine is what makes the first look readable.
//!
//! A layout is a tree of `Node`s. Every view's contents are query expressions built from
//! `EntityPath`s (their `Display` form escapes each part), so a query matches the entities the
//! recording logs part by part; `read::Decoded::views` reads the queries back for the tests.

use rerun::external::re_log_types::{BlueprintActivationCommand, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes::{ContainerBlueprint, EyeControls3D, PanelBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint};
use rerun::external::re_sdk_types::blueprint::components::{AutoLayout, AutoViews, ColumnShare, ContainerKind, Eye3DKind, IncludedContent, PanelState, QueryExpression, RootContainer, RowShare, ViewClass};
use rerun::external::re_sdk_types::components::Name;
use rerun::{EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

/// A camera: where the eye is and what it looks at, world frame [m].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Camera {
    pub eye: [f32; 3],
    pub target: [f32; 3],
}

impl Camera {
    /// A view from the front right and above onto the box `lo`..`hi` [m], far enough for the
    /// whole box to fit the viewer's default field of view (about 60 degrees: a distance of
    /// 1.1 diagonals leaves a margin on every side).
    pub(crate) fn framing(lo: [f64; 3], hi: [f64; 3]) -> Self {
        let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
        let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt().max(1e-3);
        let dir = [0.55, -0.7, 0.45];
        let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2] as f64).sqrt();
        let d = 1.1 * diag / n;
        Camera { eye: [(c[0] + d * dir[0]) as f32, (c[1] + d * dir[1]) as f32, (c[2] + d * dir[2]) as f32], target: c.map(|v| v as f32) }
    }
}

/// One view of the layout.
#[derive(Debug, Clone)]
pub(crate) struct View {
    pub class: &'static str,
    pub name: String,
    pub origin: EntityPath,
    /// query expressions, e.g. "+ machine/**", "- machine/bodies/arm/surface"
    pub contents: Vec<String>,
    pub camera: Option<Camera>,
}

/// A node of the layout tree.
#[derive(Debug, Clone)]
pub(crate) enum Node {
    Container { kind: ContainerKind, name: Option<String>, children: Vec<Node>, shares: Option<Vec<f32>> },
    View(View),
}

/// "+ path/**": everything under `path`.
pub(crate) fn under(path: &EntityPath) -> String {
    if path.is_root() { "+ /**".to_string() } else { format!("+ {path}/**") }
}

/// "- path": one entity left out.
pub(crate) fn except(path: &EntityPath) -> String {
    format!("- {path}")
}

impl Node {
    pub(crate) fn view(class: &'static str, name: impl Into<String>, origin: EntityPath, contents: Vec<String>, camera: Option<Camera>) -> Self {
        Node::View(View { class, name: name.into(), origin, contents, camera })
    }
    pub(crate) fn tabs(name: Option<String>, children: Vec<Node>) -> Self {
        Node::Container { kind: ContainerKind::Tabs, name, children, shares: None }
    }
    pub(crate) fn vertical(name: Option<String>, children: Vec<Node>, shares: Option<Vec<f32>>) -> Self {
        Node::Container { kind: ContainerKind::Vertical, name, children, shares }
    }
    pub(crate) fn horizontal(children: Vec<Node>, shares: Option<Vec<f32>>) -> Self {
        Node::Container { kind: ContainerKind::Horizontal, name: None, children, shares }
    }

    /// Logs the subtree and returns its blueprint path ("container/<id>" or "view/<id>") and id.
    fn log(&self, bp: &RecordingStream) -> RecordingStreamResult<(String, uuid::Uuid)> {
        let id = uuid::Uuid::new_v4();
        match self {
            Node::View(v) => {
                let path = format!("view/{id}");
                bp.log(format!("{path}/ViewContents"), &ViewContents::new(v.contents.iter().map(|q| QueryExpression(q.clone().into()))))?;
                bp.log(path.as_str(), &ViewBlueprint::new(ViewClass(v.class.into())).with_display_name(Name(v.name.clone().into())).with_space_origin(v.origin.to_string()))?;
                if let Some(c) = v.camera {
                    bp.log(format!("{path}/EyeControls3D"), &EyeControls3D::new().with_kind(Eye3DKind::Orbital).with_position(c.eye).with_look_target(c.target).with_eye_up([0.0, 0.0, 1.0]))?;
                }
                Ok((path, id))
            }
            Node::Container { kind, name, children, shares } => {
                let mut paths = Vec::with_capacity(children.len());
                for c in children {
                    paths.push(c.log(bp)?.0);
                }
                let path = format!("container/{id}");
                let mut arch = ContainerBlueprint::new(*kind).with_contents(paths.iter().map(|p| IncludedContent(p.clone().into())));
                if let Some(n) = name {
                    arch = arch.with_display_name(Name(n.clone().into()));
                }
                if let Some(s) = shares {
                    arch = match kind {
                        ContainerKind::Horizontal => arch.with_col_shares(s.iter().map(|&v| ColumnShare(v.into()))),
                        _ => arch.with_row_shares(s.iter().map(|&v| RowShare(v.into()))),
                    };
                }
                bp.log(path.as_str(), &arch)?;
                Ok((path, id))
            }
        }
    }
}

/// Sends `root` as the recording's default and active layout.
pub(crate) fn send(rec: &RecordingStream, root: &Node) -> Result<(), String> {
    let app = rec.store_info().map(|i| i.application_id().clone()).unwrap_or_else(|| "flexcut".into());
    let e = |e: &dyn std::fmt::Display| format!("layout: {e}");
    let (bp, storage) = RecordingStreamBuilder::new(app).recording_id(RecordingId::random()).blueprint().memory().map_err(|x| e(&x))?;
    // the viewer identifies blueprint data by this timeline
    bp.set_time_sequence("blueprint", 0);
    let (_, root_id) = root.log(&bp).map_err(|x| e(&x))?;
    bp.log("viewport", &ViewportBlueprint::new().with_root_container(RootContainer(root_id.into())).with_auto_layout(AutoLayout(false.into())).with_auto_views(AutoViews(false.into()))).map_err(|x| e(&x))?;
    // the views get the window: the blueprint tree and the selection panel start collapsed
    // (one click opens them), the time panel stays for the timelines and playback
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.log(panel, &PanelBlueprint::new().with_state(PanelState::Collapsed)).map_err(|x| e(&x))?;
    }
    bp.flush_blocking().map_err(|x| e(&x))?;
    let msgs = storage.take();
    if let Some(blueprint_id) = msgs.first().map(|m| m.store_id().clone()) {
        rec.send_blueprint(msgs, BlueprintActivationCommand { blueprint_id, make_active: true, make_default: true });
    }
    Ok(())
}
