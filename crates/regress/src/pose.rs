//! Pose goldens: a shot's posed joint world matrices, skinned vertex positions and IK reports
//! as numbers, compared with a tolerance relative to the model's size.
//!
//! ```text
//! CaseRenderer::pose ─▶ JSON bytes (`puppetry pose --json`'s document) ─▶ PoseDocument
//! golden/<case>@<time>.pose.json ─▶ read_pose_golden ─▶ PoseDocument
//!                                 compare_poses(expected, actual, pose_tolerance) ─▶ PoseComparison
//! ```
//!
//! The document is the one `puppetry pose --json` prints (`nodes`: name, glTF index and
//! column-major world matrix of every node; `primitives`: skinned positions per mesh
//! primitive; `ik`: one report per chain when the pose solved IK); this module only reads it,
//! so a golden can also be made or inspected with `puppetry pose --json`. Fields it does not
//! compare (`clip`, the solver's name) are ignored.
//!
//! **Size and errors, in metres.** The model's size is the diagonal of the box around the
//! *golden's* node positions and skinned vertices at that shot's time (its posed bounds; 1 m
//! when that box is a point), so the tolerance does not move with the change under test. A
//! shot passes when every error is at most `pose_tolerance × size`:
//! - a node: the largest difference over its world matrix's 16 elements, where the three axis
//!   columns (unitless) count times the size (a change ε there moves a point at the model's
//!   size by about ε × size) and the translation column counts as metres;
//! - a vertex: the distance between the expected and actual positions;
//! - an IK report: `reached` must agree; `position_error` and `target` differ by at most the
//!   tolerance in metres, `orientation_error` by at most `pose_tolerance` radians.

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest pose golden read, in bytes (CesiumMan's pose is about 250 KiB; a golden is one
/// shot of one model).
pub const MAX_POSE_GOLDEN: u64 = 256 << 20;

/// The default `pose_tolerance`: a fraction of the model's size.
pub const DEFAULT_POSE_TOLERANCE: f64 = 1e-5;

/// How many of the worst nodes and vertices a comparison keeps.
pub const WORST_KEPT: usize = 5;

/// One posed model as numbers: `puppetry pose --json`'s document.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
pub struct PoseDocument {
    /// Every node of the scene, parents first.
    pub nodes: Vec<PoseNode>,
    /// Skinned (or rigidly placed) positions of every mesh primitive instance.
    pub primitives: Vec<PosePrimitive>,
    /// IK reports, one per chain; empty when the pose solved no IK.
    #[serde(default)]
    pub ik: Vec<PoseIkReport>,
    /// Clip time in seconds.
    pub time: f64,
}

/// One node's world matrix.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct PoseNode {
    /// The node's name.
    pub name: String,
    /// glTF node index.
    pub node: usize,
    /// World matrix, column-major, metres.
    pub world: [f64; 16],
}

/// One primitive instance's posed positions.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct PosePrimitive {
    /// Mesh index.
    pub mesh: usize,
    /// glTF index of the node that instances the mesh.
    pub node: usize,
    /// Primitive index in the mesh.
    pub primitive: usize,
    /// World-space positions, metres.
    pub positions: Vec<[f64; 3]>,
}

/// One IK chain's outcome.
#[derive(Clone, Debug, PartialEq, Deserialize)]
pub struct PoseIkReport {
    /// `ROOT..EFFECTOR`.
    pub chain: String,
    /// Whether the target was reached within the chain's tolerance.
    pub reached: bool,
    /// Final position error, metres.
    pub position_error: f64,
    /// Final orientation error, radians, for targets with an orientation.
    #[serde(default)]
    pub orientation_error: Option<f64>,
    /// Target position, model space.
    #[serde(default)]
    pub target: Option<[f64; 3]>,
    /// Iterations used (reported, not compared).
    #[serde(default)]
    pub iterations: u32,
}

/// Why a pose document could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PoseReadError {
    /// The file could not be read (missing, not a regular file, over [`MAX_POSE_GOLDEN`]).
    #[error(transparent)]
    Read(#[from] puppetry_io::ReadError),
    /// Not a pose document.
    #[error("{file}: not a pose document: {message}")]
    Parse {
        /// The file (or `renderer` for a document the renderer returned).
        file: String,
        /// serde_json's message, with line and column.
        message: String,
    },
}

impl PoseDocument {
    /// Parses a pose document; `file` names it in errors.
    ///
    /// # Errors
    /// [`PoseReadError::Parse`] when the bytes are not a pose document.
    pub fn from_json(bytes: &[u8], file: &str) -> Result<Self, PoseReadError> {
        serde_json::from_slice(bytes).map_err(|e| PoseReadError::Parse {
            file: file.to_owned(),
            message: e.to_string(),
        })
    }

    /// The diagonal of the box around every node position and vertex, metres; 1 when the
    /// box is empty or a point.
    #[must_use]
    pub fn size(&self) -> f64 {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let points = self
            .nodes
            .iter()
            .map(|n| [n.world[12], n.world[13], n.world[14]])
            .chain(
                self.primitives
                    .iter()
                    .flat_map(|p| p.positions.iter().copied()),
            );
        for p in points {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        let d = (0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f64>().sqrt();
        if d.is_finite() && d > 0.0 { d } else { 1.0 }
    }
}

/// Reads a pose golden of at most [`MAX_POSE_GOLDEN`] bytes.
///
/// # Errors
/// [`PoseReadError`] naming the file.
pub fn read_pose_golden(path: &Path) -> Result<PoseDocument, PoseReadError> {
    let bytes = puppetry_io::read_limited(path, MAX_POSE_GOLDEN)?;
    PoseDocument::from_json(&bytes, &path.display().to_string())
}

/// One value off: a node or a vertex.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseError {
    /// The node's name, or `mesh M primitive P vertex V`.
    pub name: String,
    /// The node's glTF index, or the vertex index.
    pub index: usize,
    /// For a node, the matrix element (0..16, column-major) that is worst; absent for a vertex.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub element: Option<usize>,
    /// The golden's value(s): the element, or the position.
    pub expected: Vec<f64>,
    /// This run's value(s).
    pub actual: Vec<f64>,
    /// The error in metres (see the module docs).
    pub error: f64,
}

impl PoseError {
    fn label(&self) -> String {
        let fmt = |v: &[f64]| {
            let s: Vec<String> = v.iter().map(|x| format!("{x:.6}")).collect();
            if s.len() == 1 {
                s[0].clone()
            } else {
                format!("({})", s.join(", "))
            }
        };
        let what = match self.element {
            Some(e) => format!("{} (node {}) world[{e}]", self.name, self.index),
            None => self.name.clone(),
        };
        format!(
            "{what}: expected {} got {} (error {:.3e} m)",
            fmt(&self.expected),
            fmt(&self.actual),
            self.error
        )
    }
}

/// The outcome of comparing a shot's pose with its golden.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PoseComparison {
    /// Every value within the tolerance and the documents alike in shape.
    pub passed: bool,
    /// `pose_tolerance`, relative.
    pub relative_tolerance: f64,
    /// The model's size (the golden's [`PoseDocument::size`]), metres.
    pub size: f64,
    /// `relative_tolerance × size`, metres.
    pub tolerance: f64,
    /// Largest node or vertex error, metres.
    pub max_error: f64,
    /// Nodes off by more than the tolerance.
    pub nodes_off: usize,
    /// Vertices off by more than the tolerance.
    pub vertices_off: usize,
    /// The worst nodes, worst first (at most [`WORST_KEPT`], also when they pass).
    pub worst_nodes: Vec<PoseError>,
    /// The worst vertices, worst first (at most [`WORST_KEPT`]).
    pub worst_vertices: Vec<PoseError>,
    /// Differences in shape (node names, vertex counts) and IK reports that disagree.
    pub problems: Vec<String>,
}

impl PoseComparison {
    /// One line per reason the comparison failed; empty when it passed.
    #[must_use]
    pub fn failure_reasons(&self) -> Vec<String> {
        let mut out = self.problems.clone();
        if self.nodes_off > 0 || self.vertices_off > 0 {
            let mut line = format!(
                "pose: {} node(s) and {} vertex(es) off by more than {:.3e} m ({:e} × size {:.4} m)",
                self.nodes_off,
                self.vertices_off,
                self.tolerance,
                self.relative_tolerance,
                self.size
            );
            for e in self.worst_nodes.iter().chain(&self.worst_vertices) {
                if e.error > self.tolerance {
                    line.push_str("; ");
                    line.push_str(&e.label());
                }
            }
            out.push(line);
        }
        out
    }

    /// The worst entries as lines (for reports).
    #[must_use]
    pub fn worst_lines(&self) -> Vec<(bool, String)> {
        self.worst_nodes
            .iter()
            .chain(&self.worst_vertices)
            .map(|e| (e.error > self.tolerance, e.label()))
            .collect()
    }
}

fn keep_worst(list: &mut Vec<PoseError>, e: PoseError) {
    let at = list.partition_point(|x| x.error >= e.error);
    if at < WORST_KEPT {
        list.insert(at, e);
        list.truncate(WORST_KEPT);
    }
}

/// Compares `actual` with the golden `expected` (see the module docs for the errors and the
/// size). `relative_tolerance` is the case's `pose_tolerance`.
#[must_use]
pub fn compare_poses(
    expected: &PoseDocument,
    actual: &PoseDocument,
    relative_tolerance: f64,
) -> PoseComparison {
    let size = expected.size();
    let tolerance = relative_tolerance * size;
    let mut c = PoseComparison {
        passed: true,
        relative_tolerance,
        size,
        tolerance,
        max_error: 0.0,
        nodes_off: 0,
        vertices_off: 0,
        worst_nodes: Vec::new(),
        worst_vertices: Vec::new(),
        problems: Vec::new(),
    };
    if expected.nodes.len() != actual.nodes.len() {
        c.problems.push(format!(
            "pose: {} nodes, the golden has {}",
            actual.nodes.len(),
            expected.nodes.len()
        ));
    }
    for (e, a) in expected.nodes.iter().zip(&actual.nodes) {
        if e.name != a.name || e.node != a.node {
            c.problems.push(format!(
                "pose: node {} is {:?}, the golden's is node {} {:?}",
                a.node, a.name, e.node, e.name
            ));
            break;
        }
        let (mut worst, mut at) = (0.0_f64, 0);
        for i in 0..16 {
            let scale = if i < 12 { size } else { 1.0 };
            let d = (e.world[i] - a.world[i]).abs() * scale;
            // A NaN in either is as bad as it gets.
            let d = if d.is_nan() { f64::INFINITY } else { d };
            if d > worst {
                (worst, at) = (d, i);
            }
        }
        c.max_error = c.max_error.max(worst);
        if worst > tolerance {
            c.nodes_off += 1;
        }
        keep_worst(
            &mut c.worst_nodes,
            PoseError {
                name: e.name.clone(),
                index: e.node,
                element: Some(at),
                expected: vec![e.world[at]],
                actual: vec![a.world[at]],
                error: worst,
            },
        );
    }
    if expected.primitives.len() != actual.primitives.len() {
        c.problems.push(format!(
            "pose: {} primitives, the golden has {}",
            actual.primitives.len(),
            expected.primitives.len()
        ));
    }
    for (e, a) in expected.primitives.iter().zip(&actual.primitives) {
        let what = format!("mesh {} primitive {}", e.mesh, e.primitive);
        if (e.mesh, e.primitive, e.node) != (a.mesh, a.primitive, a.node)
            || e.positions.len() != a.positions.len()
        {
            c.problems.push(format!(
                "pose: mesh {} primitive {} (node {}, {} vertices), the golden has {what} (node {}, {} vertices)",
                a.mesh,
                a.primitive,
                a.node,
                a.positions.len(),
                e.node,
                e.positions.len()
            ));
            continue;
        }
        for (v, (pe, pa)) in e.positions.iter().zip(&a.positions).enumerate() {
            let d = (0..3).map(|i| (pe[i] - pa[i]).powi(2)).sum::<f64>().sqrt();
            let d = if d.is_nan() { f64::INFINITY } else { d };
            c.max_error = c.max_error.max(d);
            if d > tolerance {
                c.vertices_off += 1;
            }
            if c.worst_vertices.len() < WORST_KEPT
                || c.worst_vertices.last().is_some_and(|w| w.error < d)
            {
                keep_worst(
                    &mut c.worst_vertices,
                    PoseError {
                        name: format!("{what} vertex {v}"),
                        index: v,
                        element: None,
                        expected: pe.to_vec(),
                        actual: pa.to_vec(),
                        error: d,
                    },
                );
            }
        }
    }
    compare_ik(expected, actual, &mut c);
    c.passed = c.problems.is_empty() && c.nodes_off == 0 && c.vertices_off == 0;
    c
}

fn compare_ik(expected: &PoseDocument, actual: &PoseDocument, c: &mut PoseComparison) {
    let names = |d: &PoseDocument| d.ik.iter().map(|r| r.chain.clone()).collect::<Vec<_>>();
    if names(expected) != names(actual) {
        c.problems.push(format!(
            "pose: IK chains {:?}, the golden has {:?}",
            names(actual),
            names(expected)
        ));
        return;
    }
    let off = |e: f64, a: f64, tol: f64| {
        let d = (e - a).abs();
        d.is_nan() || d > tol
    };
    for (e, a) in expected.ik.iter().zip(&actual.ik) {
        let mut bad = Vec::new();
        if e.reached != a.reached {
            bad.push(format!("reached {} (golden {})", a.reached, e.reached));
        }
        if off(e.position_error, a.position_error, c.tolerance) {
            bad.push(format!(
                "position error {:.3e} m (golden {:.3e} m)",
                a.position_error, e.position_error
            ));
        }
        match (e.orientation_error, a.orientation_error) {
            (None, None) => {}
            (Some(x), Some(y)) if !off(x, y, c.relative_tolerance) => {}
            (x, y) => bad.push(format!("orientation error {y:?} rad (golden {x:?} rad)")),
        }
        match (e.target, a.target) {
            (None, None) => {}
            (Some(x), Some(y)) if (0..3).all(|i| !off(x[i], y[i], c.tolerance)) => {}
            (x, y) => bad.push(format!("target {y:?} (golden {x:?})")),
        }
        if !bad.is_empty() {
            c.problems
                .push(format!("pose: IK {}: {}", e.chain, bad.join(", ")));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> PoseDocument {
        let mut world = [0.0; 16];
        world[0] = 1.0;
        world[5] = 1.0;
        world[10] = 1.0;
        world[15] = 1.0;
        let mut tip = world;
        tip[13] = 2.0;
        PoseDocument {
            nodes: vec![
                PoseNode {
                    name: "root".into(),
                    node: 0,
                    world,
                },
                PoseNode {
                    name: "tip".into(),
                    node: 1,
                    world: tip,
                },
            ],
            primitives: vec![PosePrimitive {
                mesh: 0,
                node: 0,
                primitive: 0,
                positions: vec![[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]],
            }],
            ik: Vec::new(),
            time: 0.0,
        }
    }

    #[test]
    fn identical_documents_pass_with_zero_error() {
        let c = compare_poses(&doc(), &doc(), DEFAULT_POSE_TOLERANCE);
        assert!(c.passed, "{c:?}");
        assert_eq!(c.max_error, 0.0);
        assert_eq!(c.size, 2.0);
    }

    #[test]
    fn one_millimetre_on_one_joint_fails_naming_it() {
        let mut a = doc();
        a.nodes[1].world[12] += 1e-3;
        let c = compare_poses(&doc(), &a, DEFAULT_POSE_TOLERANCE);
        assert!(!c.passed);
        assert_eq!((c.nodes_off, c.vertices_off), (1, 0));
        assert_eq!(c.worst_nodes[0].name, "tip");
        assert_eq!(c.worst_nodes[0].element, Some(12));
        assert!((c.worst_nodes[0].error - 1e-3).abs() < 1e-12);
        assert!(c.failure_reasons()[0].contains("tip (node 1) world[12]"));
    }

    #[test]
    fn within_tolerance_passes_and_nan_fails() {
        let mut a = doc();
        a.primitives[0].positions[1][0] += 1e-6; // size 2 m: tolerance 2e-5 m
        assert!(compare_poses(&doc(), &a, DEFAULT_POSE_TOLERANCE).passed);
        a.primitives[0].positions[1][0] = f64::NAN;
        let c = compare_poses(&doc(), &a, DEFAULT_POSE_TOLERANCE);
        assert!(!c.passed);
        assert_eq!(c.worst_vertices[0].name, "mesh 0 primitive 0 vertex 1");
    }

    #[test]
    fn shape_and_ik_differences_are_problems() {
        let mut a = doc();
        a.nodes.pop();
        assert!(!compare_poses(&doc(), &a, 1e-5).passed);
        let mut e = doc();
        e.ik.push(PoseIkReport {
            chain: "root..tip".into(),
            reached: true,
            position_error: 1e-5,
            orientation_error: None,
            target: Some([0.0, 2.0, 0.0]),
            iterations: 3,
        });
        let mut a = e.clone();
        a.ik[0].reached = false;
        let c = compare_poses(&e, &a, 1e-5);
        assert!(!c.passed);
        assert!(
            c.problems[0].contains("IK root..tip: reached false"),
            "{c:?}"
        );
    }
}
