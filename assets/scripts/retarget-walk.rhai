// The built-in demo character's walk played on CesiumMan (whose joint names need the map
// file), retargeted when the script starts; the clip `retarget` returns plays like the
// model's own. Paths are relative to this file.
//
//   puppetry render ../shared/models/CesiumMan/CesiumMan.glb --script assets/scripts/retarget-walk.rhai

fn setup() {
    let walk = retarget("../demo.glb", "Walk", #{ map: "../retarget/cesiumman.toml" });
    play(walk, 1.0);
}
