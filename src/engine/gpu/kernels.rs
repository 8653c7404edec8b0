//! The flight kernel's source and its compiled pipelines: the WGSL files
//! joined in dependency order with the chosen table read, the stages a
//! pipeline keeps (override constants, so a run compiles without the stages
//! it does not use), the bound on one step's loop iterations that sizes a
//! dispatch under llvmpipe's loop guard, and the pipelines compiled on one
//! device.

use super::device::Gpu;
use super::layout::{self, TrajIn};
use crate::error::{Error, Result};
use crate::model::flight::Context;

/// The kernel's source files, in dependency order; `TABLE` stands for the
/// table lookup's files of the chosen read path.
const KERNEL_FILES: [(&str, &str); 9] = [
    ("common.wgsl", include_str!("../../../shaders/common.wgsl")),
    ("philox.wgsl", include_str!("../../../shaders/philox.wgsl")),
    ("wind.wgsl", include_str!("../../../shaders/wind.wgsl")),
    ("TABLE", ""),
    (
        "dynamics.wgsl",
        include_str!("../../../shaders/dynamics.wgsl"),
    ),
    ("path.wgsl", include_str!("../../../shaders/path.wgsl")),
    ("tether.wgsl", include_str!("../../../shaders/tether.wgsl")),
    (
        "control.wgsl",
        include_str!("../../../shaders/control.wgsl"),
    ),
    ("flight.wgsl", include_str!("../../../shaders/flight.wgsl")),
];

/// How the kernel reads the aerodynamic table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum TableRead {
    /// Eight exact `textureLoad`s of an rgba32float 3D texture.
    #[default]
    Texels,
    /// The same eight cells read from a storage buffer.
    Storage,
    /// One `textureSampleLevel` through a linear sampler (faster on some
    /// GPUs, less accurate; docs/performance.md).
    Filtered,
}

impl TableRead {
    /// The files of the lookup: how a cell is read, then the formula.
    fn files(self) -> &'static [(&'static str, &'static str)] {
        const TABLE: (&str, &str) = ("table.wgsl", include_str!("../../../shaders/table.wgsl"));
        match self {
            Self::Texels => &[
                (
                    "texel_texture.wgsl",
                    include_str!("../../../shaders/texel_texture.wgsl"),
                ),
                TABLE,
            ],
            Self::Storage => &[
                (
                    "texel_storage.wgsl",
                    include_str!("../../../shaders/texel_storage.wgsl"),
                ),
                TABLE,
            ],
            Self::Filtered => &[(
                "table_filtered.wgsl",
                include_str!("../../../shaders/table_filtered.wgsl"),
            )],
        }
    }

    /// The name `--gpu-table` takes.
    pub fn name(self) -> &'static str {
        match self {
            Self::Texels => "texels",
            Self::Storage => "storage",
            Self::Filtered => "filtered",
        }
    }
}

/// The kernel source with `table`'s lookup. With `SKYSAIL_SHADER_DIR` set
/// the files are read from that folder instead of the built-in copies
/// (kernel development without a rebuild).
pub fn kernel_source(table: TableRead) -> Result<String> {
    let dir = std::env::var_os("SKYSAIL_SHADER_DIR").map(std::path::PathBuf::from);
    let mut out = String::new();
    let files = KERNEL_FILES.iter().flat_map(|f| match f.0 {
        "TABLE" => table.files(),
        _ => std::slice::from_ref(f),
    });
    for &(name, text) in files {
        match &dir {
            Some(d) => {
                let path = d.join(name);
                out += &std::fs::read_to_string(&path).map_err(|e| Error::Gpu {
                    message: format!("SKYSAIL_SHADER_DIR: cannot read {}: {e}", path.display()),
                })?;
            }
            None => out += text,
        }
    }
    let traj_in = layout::column_accessors(&out, "TrajIn", "traj_in", false)?;
    let traj_state = layout::column_accessors(&out, "TrajState", "traj_state", true)?;
    out += &traj_in;
    out += &traj_state;
    Ok(out)
}

/// The kernel source with the exact texel lookup (what the tests parse).
pub fn shader() -> String {
    kernel_source(TableRead::Texels).expect("built-in kernel source")
}

/// Mesa's llvmpipe ends every loop of an invocation once the iterations of
/// all its loops nested in the outermost together reach this (an
/// infinite-loop guard), silently.
pub const LLVMPIPE_LOOP_LIMIT: u32 = 65_535;

/// An upper bound on the loop iterations one step of the flight kernel can
/// run, counted loop by loop from the kernel: the step loop itself and the
/// control-period loop around it; the allocation's sail candidates;
/// Philox's ten rounds per draw (two per step, three with the vertical
/// wind, three more when an invocation takes its next trajectory);
/// guidance's corner search and the tracking
/// error's three searches (each at most the path's segments, the
/// off-corridor one from the window to the end); a refill's search from
/// the start; the measured record's search (one point per step where the
/// record's spacing is at least the step, more where closer); and the
/// tether's catenary (eight Newton and four cube-root iterations per line
/// evaluation, seven evaluations a step, two at a refill) and anchor
/// search (two a step, each at most the anchor path's segments).
pub fn loop_iterations_per_step(ctx: &Context<f32>) -> u32 {
    let dt = ctx.plan.mission.step_s;
    let segments = ctx.path.segments.len() as u32;
    let draws = if ctx.vertical.on { 3 } else { 2 };
    let mut n = 2 + 7 + 10 * (draws + 3) + segments + 3 * segments + 3 * segments;
    if !ctx.record.is_empty() {
        let spacing = ctx
            .record
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]) + (w[1][1] - w[0][1])) as f64)
            .fold(f64::INFINITY, f64::min);
        let per_step = if spacing > 0.0 {
            (dt / spacing).ceil()
        } else {
            1e6
        };
        n += 2 * (1 + per_step.min(1e6) as u32);
    }
    if ctx.tether.on {
        let anchor = ctx.tether.anchor.len() as u32;
        n += 9 * (8 + 4) + 3 * anchor;
    }
    n
}

/// The stages a flight pipeline keeps. Each stage a run does not use is an
/// override constant set false (`shaders/common.wgsl`), which the driver's
/// compiler folds, so a free flight's pipeline holds no tether, measured
/// record, gust or vertical code instead of branching around it each step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Stages {
    pub tether: bool,
    pub vertical: bool,
    pub buoyancy: bool,
    pub record: bool,
    pub gusts: bool,
    /// Trace rows: kept only where some trajectory of the chunk is traced.
    pub traces: bool,
}

impl Stages {
    /// Every stage (what a pipeline built without knowing the run keeps).
    pub const ALL: Self = Self {
        tether: true,
        vertical: true,
        buoyancy: true,
        record: true,
        gusts: true,
        traces: true,
    };

    /// The stages `ctx`'s run uses, over the trajectories `tin`, `traced`
    /// whether any of them keeps a trace.
    pub fn of(ctx: &Context<f32>, tin: &[TrajIn], traced: bool) -> Self {
        Self {
            tether: ctx.tether.on,
            vertical: ctx.vertical.on,
            buoyancy: ctx.vertical.control,
            record: !ctx.record.is_empty(),
            gusts: tin.iter().any(|t| t.gust_p > 0.0),
            traces: traced,
        }
    }

    /// The pipeline constants (`override` names of the kernel).
    pub fn constants(self) -> [(&'static str, f64); 6] {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        [
            ("TETHER", b(self.tether)),
            ("VERTICAL", b(self.vertical)),
            ("BUOYANCY", b(self.buoyancy)),
            ("RECORD", b(self.record)),
            ("GUSTS", b(self.gusts)),
            ("TRACES", b(self.traces)),
        ]
    }
}

fn compute_pipeline(
    gpu: &Gpu,
    layout: &wgpu::PipelineLayout,
    module: &wgpu::ShaderModule,
    entry: &str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    gpu.device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(layout),
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            cache: None,
        })
}

/// Whether what was created under `scope` compiled: the validation error
/// naming `what` and the adapter, or the device's own error.
fn compiled(gpu: &Gpu, scope: wgpu::ErrorScopeGuard, what: &str) -> Result<()> {
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(Error::Gpu {
            message: format!("{what} did not compile on {}: {e}", gpu.describe()),
        });
    }
    gpu.check()
}

/// Compiled pipelines on one device.
pub(super) struct Kernels {
    pub(super) layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    module: wgpu::ShaderModule,
    /// The flight pipelines compiled so far, one per set of stages.
    fly: std::sync::Mutex<std::collections::HashMap<Stages, wgpu::ComputePipeline>>,
    pub(super) philox: wgpu::ComputePipeline,
    pub(super) probe: wgpu::ComputePipeline,
    pub(super) math: wgpu::ComputePipeline,
    /// `line_probe`: the catenary and the winch's planning at given points.
    pub(super) line: wgpu::ComputePipeline,
    /// Sampler of the filtered variant.
    pub(super) sampler: Option<wgpu::Sampler>,
}

fn storage(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

impl Kernels {
    pub(super) fn new(gpu: &Gpu, table: TableRead) -> Result<Self> {
        let device = &gpu.device;
        let filtered = table == TableRead::Filtered;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let source = kernel_source(table)?;
        let desc = wgpu::ShaderModuleDescriptor {
            label: Some("skysail flight kernel"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        };
        let module = device.create_shader_module(desc);
        let mut entries = vec![
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            storage(1, true),
            storage(2, false),
            storage(3, true),
            wgpu::BindGroupLayoutEntry {
                binding: 4,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float {
                        filterable: filtered,
                    },
                    view_dimension: wgpu::TextureViewDimension::D3,
                    multisampled: false,
                },
                count: None,
            },
            storage(5, false),
            storage(7, true),
            storage(8, false),
            storage(9, true),
            storage(10, false),
            storage(11, false),
        ];
        if filtered {
            entries.push(wgpu::BindGroupLayoutEntry {
                binding: 6,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            });
        }
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("skysail bindings"),
            entries: &entries,
        });
        let sampler = filtered.then(|| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("table sampler"),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                address_mode_w: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            })
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("skysail pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| compute_pipeline(gpu, &pipeline_layout, &module, entry, &[]);
        let philox = pipeline("philox_check");
        let probe = pipeline("table_probe");
        let math = pipeline("math_probe");
        let line = pipeline("line_probe");
        compiled(gpu, scope, "the flight kernel")?;
        Ok(Self {
            layout,
            pipeline_layout,
            module,
            fly: Default::default(),
            philox,
            probe,
            math,
            line,
            sampler,
        })
    }

    /// The flight pipeline keeping `stages`, compiled on first use.
    pub(super) fn fly(&self, gpu: &Gpu, stages: Stages) -> Result<wgpu::ComputePipeline> {
        let mut cache = self.fly.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(p) = cache.get(&stages) {
            return Ok(p.clone());
        }
        let scope = gpu.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipeline = compute_pipeline(
            gpu,
            &self.pipeline_layout,
            &self.module,
            "fly",
            &stages.constants(),
        );
        compiled(gpu, scope, &format!("the flight kernel ({stages:?})"))?;
        cache.insert(stages, pipeline.clone());
        Ok(pipeline)
    }
}
