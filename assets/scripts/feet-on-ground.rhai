// The demo character walks on uneven ground: each foot's IK target is its keyframe (FK)
// position, lifted where the ground is higher, so the feet never sink into it.
//
//   puppetry render --script assets/scripts/feet-on-ground.rhai --frames 0..2 --fps 30 -o feet.gif

// Height of the ground at (x, z), metres: gentle bumps between 0 and 6 cm.
fn ground(x, z) {
    0.03 + 0.02 * sin(9.0 * x + 1.0) + 0.01 * cos(7.0 * z)
}

// The ankle sits this far above the sole.
const ANKLE = 0.08;

fn setup() {
    play("Walk", 1.0);
    for side in ["Left", "Right"] {
        chain(side + "_leg", side + "UpLeg", side + "Foot");   // thigh, shin, foot
        solver(side + "_leg", "two-bone");
    }
}

// The FK ankle position, clamped to stay at least ANKLE above the ground under it.
fn planted(p) {
    let floor = ground(p.x, p.z) + global::ANKLE;
    vec3(p.x, max(p.y, floor), p.z)
}

fn frame(t) {
    for side in ["Left", "Right"] {
        target(side + "_leg", planted(joint_position(side + "Foot")));
    }
}
