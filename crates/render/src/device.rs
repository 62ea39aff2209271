//! The wgpu instance, adapter, device and queue, and how the adapter is chosen.
//!
//! ```text
//!  AdapterChoice ──Gpu::new──▶ enumerate (Vulkan/Metal/DX12) ──none──▶ enumerate (GL)
//!                                  │ rank: discrete > integrated > virtual > CPU (llvmpipe)
//!                                  ▼
//!                          Gpu { device, queue, AdapterInfo }
//! ```

use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Which adapter to use.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum AdapterChoice {
    /// A real GPU when present, else a CPU Vulkan adapter (lavapipe), else wgpu's GL backend.
    #[default]
    Auto,
    /// The best adapter of this backend.
    Backend(wgpu::Backend),
    /// The first adapter whose name contains this text (case-insensitive), e.g. `llvmpipe`.
    Name(String),
}

impl FromStr for AdapterChoice {
    type Err = std::convert::Infallible;

    /// `auto`, a backend (`vulkan`, `gl`, `metal`, `dx12`), or any other text as an
    /// adapter name fragment.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().to_ascii_lowercase().as_str() {
            "" | "auto" => Self::Auto,
            "vulkan" | "vk" => Self::Backend(wgpu::Backend::Vulkan),
            "gl" | "gles" | "opengl" => Self::Backend(wgpu::Backend::Gl),
            "metal" => Self::Backend(wgpu::Backend::Metal),
            "dx12" | "d3d12" => Self::Backend(wgpu::Backend::Dx12),
            _ => Self::Name(s.trim().to_string()),
        })
    }
}

impl fmt::Display for AdapterChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Auto => f.write_str("auto"),
            Self::Backend(b) => write!(f, "backend {b}"),
            Self::Name(n) => write!(f, "adapter named like {n:?}"),
        }
    }
}

/// What the chosen adapter is, as stored in every PNG written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AdapterInfo {
    /// Device name, e.g. `llvmpipe (LLVM 15.0.7, 256 bits)`.
    pub name: String,
    /// Backend, lower case: `vulkan`, `gl`, `metal`, `dx12`.
    pub backend: String,
    /// Driver name and version, e.g. `llvmpipe / Mesa 23.2.1`.
    pub driver: String,
    /// Device type: `discrete`, `integrated`, `virtual`, `cpu` or `other`.
    pub device_type: String,
}

impl AdapterInfo {
    fn from_wgpu(info: &wgpu::AdapterInfo) -> Self {
        let driver = match (info.driver.is_empty(), info.driver_info.is_empty()) {
            (false, false) => format!("{} / {}", info.driver, info.driver_info),
            (false, true) => info.driver.clone(),
            (true, false) => info.driver_info.clone(),
            (true, true) => String::new(),
        };
        Self {
            name: info.name.clone(),
            backend: info.backend.to_str().to_string(),
            driver,
            device_type: match info.device_type {
                wgpu::DeviceType::DiscreteGpu => "discrete",
                wgpu::DeviceType::IntegratedGpu => "integrated",
                wgpu::DeviceType::VirtualGpu => "virtual",
                wgpu::DeviceType::Cpu => "cpu",
                wgpu::DeviceType::Other => "other",
            }
            .to_string(),
        }
    }
}

impl fmt::Display for AdapterInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}, {}, driver {})",
            self.name, self.backend, self.device_type, self.driver
        )
    }
}

/// Why no device could be created.
#[derive(Debug, Error)]
pub enum DeviceError {
    /// No adapter at all.
    #[error(
        "no GPU adapter found (wanted: {choice}; saw: {seen}). On a machine without a GPU install \
         lavapipe, Mesa's CPU Vulkan driver: `apt-get install mesa-vulkan-drivers`"
    )]
    NoAdapter {
        /// What was asked for.
        choice: AdapterChoice,
        /// The adapters that were found, comma separated (or `none`).
        seen: String,
    },
    /// The adapter refused to create a device.
    #[error("adapter {adapter} could not create a device: {source}")]
    RequestDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        source: wgpu::RequestDeviceError,
    },
    /// The adapter allows fewer textures per shader stage than the PBR pass binds.
    #[error(
        "adapter {adapter} allows {have} sampled textures per shader stage; puppetry's PBR pass \
         binds {need} (the material's 17 and the frame's 4)"
    )]
    TooFewTextures {
        /// The adapter's name.
        adapter: String,
        /// Its `max_sampled_textures_per_shader_stage`.
        have: u32,
        /// [`PBR_SAMPLED_TEXTURES`].
        need: u32,
    },
}

/// Sampled textures the PBR pass's fragment stage binds: the frame's shadow map and three
/// environment maps, and the material's [`crate::gpu_types::MATERIAL_TEXTURES`].
pub const PBR_SAMPLED_TEXTURES: u32 = 4 + crate::gpu_types::MATERIAL_TEXTURES as u32;

/// A wgpu device and queue on the chosen adapter. Cheap to share by reference; every other
/// GPU object in this crate is created from it.
#[derive(Debug)]
pub struct Gpu {
    /// The instance (also needed to create window surfaces).
    pub instance: wgpu::Instance,
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// The queue.
    pub queue: wgpu::Queue,
    /// What the adapter is.
    pub info: AdapterInfo,
}

fn rank(info: &wgpu::AdapterInfo) -> u32 {
    let ty = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 50,
        wgpu::DeviceType::IntegratedGpu => 40,
        wgpu::DeviceType::VirtualGpu => 30,
        wgpu::DeviceType::Cpu => 20,
        wgpu::DeviceType::Other => 10,
    };
    // Within a type, Vulkan/Metal/DX12 before GL.
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 2,
        wgpu::Backend::Gl => 1,
        _ => 0,
    };
    ty * 4 + backend
}

fn matches(choice: &AdapterChoice, info: &wgpu::AdapterInfo) -> bool {
    match choice {
        AdapterChoice::Auto => true,
        AdapterChoice::Backend(b) => info.backend == *b,
        AdapterChoice::Name(n) => info
            .name
            .to_ascii_lowercase()
            .contains(&n.to_ascii_lowercase()),
    }
}

fn instance(backends: wgpu::Backends) -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    desc.flags = wgpu::InstanceFlags::empty().with_env();
    wgpu::Instance::new(desc)
}

impl Gpu {
    /// Picks an adapter as `choice` says and opens a device on it.
    ///
    /// # Errors
    /// [`DeviceError::NoAdapter`] when nothing matches (the message says how to install
    /// lavapipe), [`DeviceError::RequestDevice`] when the adapter fails.
    pub fn new(choice: &AdapterChoice) -> Result<Self, DeviceError> {
        pollster::block_on(Self::new_async(choice))
    }

    async fn new_async(choice: &AdapterChoice) -> Result<Self, DeviceError> {
        let primary = wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12;
        let mut seen = Vec::new();
        let mut pick = None;
        // GL is only tried when the native backends give nothing (or when asked for):
        // creating a GL context is slow and it is the weakest backend.
        let passes: &[wgpu::Backends] = match choice {
            AdapterChoice::Backend(wgpu::Backend::Gl) => &[wgpu::Backends::GL],
            _ => &[primary, wgpu::Backends::GL],
        };
        for &backends in passes {
            let inst = instance(backends);
            let adapters = inst.enumerate_adapters(backends).await;
            let best = adapters
                .into_iter()
                .inspect(|a| {
                    let i = a.get_info();
                    seen.push(format!("{} ({})", i.name, i.backend));
                })
                .filter(|a| matches(choice, &a.get_info()))
                .max_by_key(|a| rank(&a.get_info()));
            if let Some(adapter) = best {
                pick = Some((inst, adapter));
                break;
            }
        }
        let Some((instance, adapter)) = pick else {
            return Err(DeviceError::NoAdapter {
                choice: choice.clone(),
                seen: if seen.is_empty() {
                    "none".into()
                } else {
                    seen.join(", ")
                },
            });
        };
        let info = AdapterInfo::from_wgpu(&adapter.get_info());
        let have = adapter.limits().max_sampled_textures_per_shader_stage;
        if have < PBR_SAMPLED_TEXTURES {
            return Err(DeviceError::TooFewTextures {
                adapter: info.name.clone(),
                have,
                need: PBR_SAMPLED_TEXTURES,
            });
        }
        let features = adapter.features() & wgpu::Features::PIPELINE_CACHE;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("puppetry device"),
                required_features: features,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|source| DeviceError::RequestDevice {
                adapter: info.name.clone(),
                source,
            })?;
        log::info!("puppetry-render: using {info}");
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            info,
        })
    }

    /// Blocks until all submitted work is done.
    pub fn wait(&self) {
        // A poll error means the device is lost; the next map/submit reports it.
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choice_parses() {
        assert_eq!(
            "auto".parse::<AdapterChoice>().unwrap(),
            AdapterChoice::Auto
        );
        assert_eq!(
            "Vulkan".parse::<AdapterChoice>().unwrap(),
            AdapterChoice::Backend(wgpu::Backend::Vulkan)
        );
        assert_eq!(
            "gl".parse::<AdapterChoice>().unwrap(),
            AdapterChoice::Backend(wgpu::Backend::Gl)
        );
        assert_eq!(
            "llvmpipe".parse::<AdapterChoice>().unwrap(),
            AdapterChoice::Name("llvmpipe".into())
        );
    }

    #[test]
    fn no_adapter_message_says_how_to_install_lavapipe() {
        let e = Gpu::new(&AdapterChoice::Name("no-such-adapter-xyz".into())).unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("apt-get install mesa-vulkan-drivers"), "{msg}");
        assert!(msg.contains("no-such-adapter-xyz"), "{msg}");
    }
}
