// The lecture's planar two-link arm (assets/rigs/planar-arm.toml: l1 = 0.6 m, l2 = 0.4 m,
// revolute joints about the DH z axis) tracing a figure-eight with the closed-form
// two-bone solver.
//
//   puppetry rig assets/rigs/planar-arm.toml -o arm.glb
//   puppetry render arm.glb --rig assets/rigs/planar-arm.toml \
//       --script assets/scripts/planar-arm-figure8.rhai --frames 0..4 --fps 30 -o arm.gif
//
// The arm's plane is the DH x-y plane; the model stands it up with DH z along glTF +Y,
// so DH x is glTF +X and DH y is glTF -Z.

// One loop of the figure every `period` seconds.
const PERIOD = 4.0;

fn setup() {
    chain("arm", "shoulder", "effector");
    solver("arm", "two-bone");
}

// The figure-eight (a lemniscate of Gerono) in the arm's plane, DH coordinates (metres),
// relative to the shoulder: centred 0.6 m out, 0.5 m wide and 0.3 m tall, all inside the
// reachable annulus 0.2 m <= r <= 1.0 m.
fn figure(t) {
    let w = 2.0 * PI() * t / global::PERIOD;
    [0.6 + 0.25 * sin(w), 0.15 * sin(2.0 * w)]
}

fn frame(t) {
    let p = figure(t);
    let shoulder = joint_position("shoulder");
    target("arm", shoulder + vec3(p[0], 0.0, -p[1]));
}
