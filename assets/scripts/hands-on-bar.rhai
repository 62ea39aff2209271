// Two hands holding one bar: two chains from the spine (they share Spine and Chest),
// solved together as one stacked-Jacobian system (damped least squares). The bar, 0.5 m
// long, sways in front of the chest and tilts; each hand holds one end.
//
//   puppetry render --script assets/scripts/hands-on-bar.rhai --frames 0..4 --fps 30 -o bar.gif

const HALF = 0.25;

fn setup() {
    chain("left", "Spine", "LeftHand");
    chain("right", "Spine", "RightHand");
    solver("left", "dls");
    solver("right", "dls");
    ik_iterations("left", 200);
    ik_iterations("right", 200);
}

// The bar's centre and direction (unit, left end minus right end) at time t.
fn bar_centre(t) {
    vec3(0.08 * sin(PI() * t / 2.0), 1.20 + 0.06 * sin(PI() * t), 0.38)
}

fn bar_direction(t) {
    let tilt = 0.3 * sin(PI() * t / 2.0);   // radians
    vec3(cos(tilt), sin(tilt), 0.0)
}

fn frame(t) {
    let c = bar_centre(t);
    let d = bar_direction(t) * global::HALF;
    target("left", c + d);
    target("right", c - d);
}
