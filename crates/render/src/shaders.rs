//! The WGSL sources of every pass (`shaders/*.wgsl` at the workspace root, embedded at
//! compile time) and how they are put together: `common.wgsl` holds the structs and
//! helpers every pass shares and is prepended to each pass file.

/// Shared structs and helpers (`shaders/common.wgsl`).
pub const COMMON: &str = include_str!("../../../shaders/common.wgsl");

/// A pass file: its name (file stem) and source, without the common prelude.
#[derive(Clone, Copy, Debug)]
pub struct PassSource {
    /// File stem, e.g. `skinning`.
    pub name: &'static str,
    /// The file's WGSL.
    pub source: &'static str,
}

/// Every pass file in `shaders/`, in no particular order.
pub const PASSES: &[PassSource] = &[
    PassSource {
        name: "skinning",
        source: include_str!("../../../shaders/skinning.wgsl"),
    },
    PassSource {
        name: "mipmap",
        source: include_str!("../../../shaders/mipmap.wgsl"),
    },
    PassSource {
        name: "pbr",
        source: include_str!("../../../shaders/pbr.wgsl"),
    },
    PassSource {
        name: "shadow",
        source: include_str!("../../../shaders/shadow.wgsl"),
    },
    PassSource {
        name: "floor",
        source: include_str!("../../../shaders/floor.wgsl"),
    },
    PassSource {
        name: "overlay",
        source: include_str!("../../../shaders/overlay.wgsl"),
    },
    PassSource {
        name: "sky",
        source: include_str!("../../../shaders/sky.wgsl"),
    },
    PassSource {
        name: "ibl",
        source: include_str!("../../../shaders/ibl.wgsl"),
    },
    PassSource {
        name: "mesh_lines",
        source: include_str!("../../../shaders/mesh_lines.wgsl"),
    },
];

/// The complete WGSL of a pass: the common prelude followed by the pass file.
#[must_use]
pub fn compose(pass: &PassSource) -> String {
    let mut s = String::with_capacity(COMMON.len() + pass.source.len() + 1);
    s.push_str(COMMON);
    s.push('\n');
    s.push_str(pass.source);
    s
}

/// The pass named `name`.
///
/// # Panics
/// When no such pass is embedded (a bug in this crate, never data).
#[must_use]
pub(crate) fn pass(name: &str) -> &'static PassSource {
    PASSES
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("shader pass {name} is not embedded"))
}

/// Creates the shader module of a pass.
pub(crate) fn module(device: &wgpu::Device, name: &str) -> wgpu::ShaderModule {
    let src = compose(pass(name));
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn validate(name: &str, src: &str) {
        let module = naga::front::wgsl::parse_str(src)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
    }

    /// Every `.wgsl` file in `shaders/` is embedded as a pass (or is the prelude) and
    /// parses and validates with naga.
    #[test]
    fn every_shader_file_validates() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders");
        let mut seen = 0;
        for entry in std::fs::read_dir(dir).expect("shaders/ exists") {
            let path = entry.expect("readable dir entry").path();
            if path.extension().and_then(|e| e.to_str()) != Some("wgsl") {
                continue;
            }
            seen += 1;
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or_default();
            let on_disk = std::fs::read_to_string(&path).expect("readable shader");
            if stem == "common" {
                assert_eq!(on_disk, COMMON);
                validate("common", COMMON);
                continue;
            }
            let pass = PASSES
                .iter()
                .find(|p| p.name == stem)
                .unwrap_or_else(|| panic!("{} is not embedded in PASSES", path.display()));
            assert_eq!(on_disk, pass.source, "{stem} embedded copy is stale");
            validate(stem, &compose(pass));
        }
        assert_eq!(seen, PASSES.len() + 1, "every pass file plus common.wgsl");
    }
}
