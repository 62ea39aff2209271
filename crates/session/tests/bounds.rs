//! Animated bounds follow `--skinning`: a dual-quaternion frame is bounded by its own
//! vertices, not by the linear-blend ones (the camera frames what is drawn).

use puppetry_session::rig::skinning::SkinningMethod;
use puppetry_session::{Aabb, Animator, ClipRef, Model, ModelSpec, PoseSpec, frame_bounds};
use std::path::Path;

const ROBOT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../../shared/models/RobotExpressive/RobotExpressive.glb"
);
/// A time where RobotExpressive's clip 0 bends a blended joint far enough for the two
/// methods' boxes to differ by 1.6 cm (of 5.8 m).
const T: f32 = 0.8333333;

/// The AABB of every skinned vertex, computed here from `posed_positions_with`.
fn vertex_box(model: &Model, frame: &puppetry_session::Frame, s: SkinningMethod) -> Aabb {
    let mut b = Aabb::EMPTY;
    for (i, inst) in model.asset.instances.iter().enumerate() {
        for p in 0..model.asset.meshes[inst.mesh].primitives.len() {
            for v in model.posed_positions_with(frame, i, p, s).expect("skin") {
                b.add_point(v);
            }
        }
    }
    b
}

fn animator(skinning: &str) -> Animator {
    let model = Model::load(Path::new(ROBOT), &ModelSpec::default()).expect("RobotExpressive");
    let pose = PoseSpec {
        clip: Some(ClipRef::Index(0)),
        skinning: skinning.parse().expect("skinning"),
        ..PoseSpec::default()
    };
    Animator::new(model, &pose).expect("animator")
}

#[test]
fn dual_quaternion_bounds_are_the_dual_quaternion_vertices() {
    let mut a = animator("dual-quaternion");
    let (frame, _) = a.frame_at(T).expect("frame");
    let dq = SkinningMethod::DualQuaternion;
    let got = frame_bounds(&a.model, &frame, dq).expect("bounds");
    assert_eq!(got, vertex_box(&a.model, &frame, dq));
    let linear = frame_bounds(&a.model, &frame, SkinningMethod::Linear).expect("bounds");
    let gap = (got.min - linear.min)
        .abs()
        .max((got.max - linear.max).abs())
        .max_element();
    assert!(
        gap > 1e-2,
        "the two methods give the same box ({gap} m): the test shows nothing"
    );

    // The animator's bounds are the union of its own method's frames.
    let times = puppetry_session::bound_times(&[T], false, Some(a.model.asset.clips[0].duration));
    let mut want = Aabb::EMPTY;
    for &t in &times {
        let (f, _) = a.frame_at(t).expect("frame");
        want = want.union(vertex_box(&a.model, &f, dq));
    }
    assert_eq!(a.animated_bounds(&[T]).expect("bounds"), want.or_unit());
    let mut lin = animator("linear");
    assert_ne!(lin.animated_bounds(&[T]).expect("bounds"), want.or_unit());
}
