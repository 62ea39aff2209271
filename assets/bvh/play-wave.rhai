// Plays wave.bvh's clip once, for `puppetry bake` (a BVH file becomes a GLB animation).
fn setup() {
    play("wave", 1.0, #{ looping: false });
}

fn frame(t) {}
