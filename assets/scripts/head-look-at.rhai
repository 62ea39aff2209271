// The demo character waves while its head follows a point that sweeps left and right
// in front of it (an aim constraint: the head's local +Z, its face, points at the target).
//
//   puppetry render --script assets/scripts/head-look-at.rhai --frames 0..4 --fps 30 -o look.gif

fn setup() {
    play("Wave", 1.0);
}

// The point looked at: 2 m in front, at eye height, swinging 1.1 m to each side every
// 4 seconds and bobbing a little.
fn gaze(t) {
    vec3(1.1 * sin(PI() * t / 2.0), 1.6 + 0.1 * sin(PI() * t), 2.0)
}

fn frame(t) {
    look_at("Head", gaze(t));
}
