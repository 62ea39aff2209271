// The demo character walks while its left hand traces a circle in front of the chest,
// blending from the walk (FK) into the reach (IK) over the first second.
//
//   puppetry render --script assets/scripts/hand-circle.rhai --frames 0..3 --fps 30 -o hand.gif

fn setup() {
    play("Walk", 1.0);
    chain("left_arm", "LeftUpperArm", "LeftHand");   // upper arm, forearm, hand
    solver("left_arm", "two-bone");
}

fn frame(t) {
    // The circle is anchored to the shoulder of this frame's walk pose (FK), so it sways
    // with the body: 0.12 m radius, a turn every 2 seconds, 0.3 m in front.
    let shoulder = joint_position("LeftUpperArm");
    let w = PI() * t;
    let centre = shoulder + vec3(0.05, -0.12, 0.30);
    target("left_arm", centre + vec3(0.12 * cos(w), 0.12 * sin(w), 0.0));
    ik_weight("left_arm", smoothstep(0.0, 1.0, t));
}
