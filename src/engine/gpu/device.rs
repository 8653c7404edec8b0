//! Getting a device: adapter choice, limits, and the adapter list.
//!
//! Kept apart from the work so that tests and benchmarks can pass their own
//! device (the wgpu examples' habit).

use crate::error::{Error, Result};

/// An opened device and what it can do.
pub struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    /// Whether rgba32float textures can be filtered by a sampler.
    pub float32_filterable: bool,
    lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    errors: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

/// Which adapters a request accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Want {
    /// Any adapter, software rasterisers (Mesa's llvmpipe) included.
    Any,
    /// Hardware only (integrated, discrete or virtual GPUs).
    Hardware,
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle())
}

/// A one-line description of an adapter.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
}

fn is_hardware(info: &wgpu::AdapterInfo) -> bool {
    matches!(
        info.device_type,
        wgpu::DeviceType::DiscreteGpu
            | wgpu::DeviceType::IntegratedGpu
            | wgpu::DeviceType::VirtualGpu
    )
}

fn rank(info: &wgpu::AdapterInfo) -> u8 {
    match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

/// Every adapter wgpu finds, best first.
pub fn adapters() -> Vec<wgpu::Adapter> {
    let mut list = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
    list.sort_by_key(|a| rank(&a.get_info()));
    list
}

impl Gpu {
    /// Opens the best adapter that `want` accepts, with the adapter's own limits.
    pub fn open(want: Want) -> Result<Self> {
        let adapter = adapters()
            .into_iter()
            .find(|a| want == Want::Any || is_hardware(&a.get_info()))
            .ok_or_else(|| Error::Gpu {
                message: match want {
                    Want::Any => "no GPU adapter found (on Linux, install a Vulkan driver, e.g. \
                                  `apt-get install mesa-vulkan-drivers libvulkan1` for the software one)"
                        .into(),
                    Want::Hardware => "no hardware GPU adapter found".into(),
                },
            })?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let float32_filterable = adapter
            .features()
            .contains(wgpu::Features::FLOAT32_FILTERABLE);
        let features = if float32_filterable {
            wgpu::Features::FLOAT32_FILTERABLE
        } else {
            wgpu::Features::empty()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("skysail"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu {
            message: format!("cannot open {}: {e}", describe(&info)),
        })?;
        let lost = std::sync::Arc::new(std::sync::Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            *flag.lock().unwrap_or_else(|e| e.into_inner()) =
                Some(format!("{reason:?}: {message}"));
        });
        // Errors outside an error scope are collected, not raised as panics.
        let errors = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            sink.lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(e.to_string());
        }));
        Ok(Self {
            device,
            queue,
            info,
            limits,
            float32_filterable,
            lost,
            errors,
        })
    }

    pub fn describe(&self) -> String {
        describe(&self.info)
    }

    pub fn is_hardware(&self) -> bool {
        is_hardware(&self.info)
    }

    /// An error if the device was lost or an operation failed since the last check.
    pub fn check(&self) -> Result<()> {
        self.check_lost()?;
        let mut errors = self.errors.lock().unwrap_or_else(|e| e.into_inner());
        if errors.is_empty() {
            return Ok(());
        }
        let message = errors.join("; ");
        errors.clear();
        Err(Error::Gpu {
            message: format!("{}: {message}", self.describe()),
        })
    }

    /// An error if the device was lost.
    pub fn check_lost(&self) -> Result<()> {
        match self.lost.lock().unwrap_or_else(|e| e.into_inner()).clone() {
            Some(why) => Err(Error::GpuLost {
                message: format!("{} was lost ({why})", self.describe()),
            }),
            None => Ok(()),
        }
    }
}
