//! `skysail devices`: the GPU adapters wgpu finds, and their limits.

use super::*;

/// `skysail devices`.
pub fn devices() -> Result<()> {
    let list = crate::engine::gpu::device::adapters();
    if list.is_empty() {
        say!("no GPU adapters found (on Linux: apt-get install mesa-vulkan-drivers libvulkan1 gives a software one)");
    }
    for a in list {
        let i = a.get_info();
        let l = a.limits();
        say!("{}", crate::engine::gpu::device::describe(&i));
        say!("  driver: {} {}", i.driver, i.driver_info);
        say!(
            "  max storage binding {} MiB, max buffer {} MiB, max workgroups per dimension {}, \
             max invocations per workgroup {}, max 3D texture {}, FLOAT32_FILTERABLE {}",
            l.max_storage_buffer_binding_size >> 20,
            l.max_buffer_size >> 20,
            l.max_compute_workgroups_per_dimension,
            l.max_compute_invocations_per_workgroup,
            l.max_texture_dimension_3d,
            a.features().contains(wgpu::Features::FLOAT32_FILTERABLE)
        );
    }
    Ok(())
}
