//! GPU tests of the device and offscreen target. They need an adapter (lavapipe counts)
//! and fail, not skip, without one.

use puppetry_render::{Gpu, OffscreenTarget, RgbaImage};

pub fn adapter_info_is_filled(gpu: &Gpu) {
    assert!(!gpu.info.name.is_empty());
    assert!(["vulkan", "gl", "metal", "dx12"].contains(&gpu.info.backend.as_str()));
}

/// A clear of an odd-sized target (rows padded 268 → 512 bytes) reads back exactly.
pub fn clear_reads_back_unpadded(gpu: &Gpu) {
    let target = OffscreenTarget::new(&gpu.device, 67, 5).unwrap();
    let mut enc = gpu.device.create_command_encoder(&Default::default());
    {
        let _pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("clear"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &target.view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    // linear 0.5 -> sRGB 188
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 1.0,
                        g: 0.5,
                        b: 0.0,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
    }
    target.encode_readback(&mut enc);
    gpu.queue.submit([enc.finish()]);
    let mut img = RgbaImage::default();
    target.read_into(&gpu.device, &mut img).unwrap();
    assert_eq!(
        (img.width, img.height, img.rgba8.len()),
        (67, 5, 67 * 5 * 4)
    );
    for y in 0..5 {
        for x in 0..67 {
            assert_eq!(img.pixel(x, y), [255, 188, 0, 255], "pixel {x},{y}");
        }
    }
}
