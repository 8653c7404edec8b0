//! The GPU engine: whole trajectories in WGSL compute shaders through wgpu.
//!
//! Every wgpu call of skysail lives under this module. One invocation flies
//! one trajectory (wind, table lookup, controller, RK4, metrics); a dispatch
//! covers many steps and the state stays on the device between dispatches,
//! so the host only writes a small uniform per dispatch and reads back once
//! per chunk. Trajectories are split into chunks that fit the adapter's
//! storage-binding and workgroup limits, and time into dispatches sized
//! (from the measured speed) to stay well under a watchdog's limit.
//! `device` opens an adapter, `kernels` joins the WGSL and compiles its
//! pipelines, `layout` holds the structs shared with the kernel; this file
//! sizes and runs the chunks and dispatches.

pub mod device;
mod kernels;
pub mod layout;

use super::{Engine, Precision, RunOutput, Timings};
use crate::error::{Error, Result};
use crate::model::flight::{summarize, Context, TraceRow, TrajectoryConsts};
use crate::model::Plan;
pub use device::{Gpu, Want};
use kernels::Kernels;
pub use kernels::{
    kernel_source, loop_iterations_per_step, shader, Stages, TableRead, LLVMPIPE_LOOP_LIMIT,
};
use layout::{Params, Segment, TrajIn, TrajState, TRACE_WIDTH};
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;
use wgpu::util::DeviceExt;

const WORKGROUP: u32 = 64;

/// A flight invocation without a trajectory (`shaders/flight.wgsl`).
const NO_TRAJECTORY: u32 = u32::MAX;

/// Most steps one dispatch integrates. On a hardware GPU the cap costs one
/// submit per 2048 steps; on llvmpipe `loop_cap` is lower.
pub const MAX_STEPS_PER_DISPATCH: u32 = 2048;

/// Steps a dispatch should cover at least, when chunks are sized automatically.
pub const MIN_STEPS_PER_DISPATCH: u32 = 16;

/// Trajectories in the first chunk when chunks are sized automatically.
pub const FIRST_CHUNK: u32 = 65_536;

/// The wgpu backend.
pub struct GpuEngine {
    pub gpu: Arc<Gpu>,
    kernels: Kernels,
    /// Most trajectories per chunk (`None`: as many as the limits allow).
    pub chunk: Option<u32>,
    /// Steps per dispatch (`None`: sized from the measured speed).
    pub steps_per_dispatch: Option<u32>,
    /// Wall time aimed at for one dispatch, s.
    pub target_dispatch_s: f64,
    /// How the kernel reads the table.
    pub table: TableRead,
    /// Invocations of the flight kernel per chunk (`None`: sized for the
    /// adapter); each takes the chunk's trajectories one after another.
    pub slots: Option<u32>,
    /// Filtered path only: store the table as rgba16float even where
    /// rgba32float could be filtered (what adapters without FLOAT32_FILTERABLE get).
    pub half_table: bool,
}

struct Buffers {
    params: wgpu::Buffer,
    traj_in: wgpu::Buffer,
    state: wgpu::Buffer,
    segments: wgpu::Buffer,
    texture: wgpu::TextureView,
    traces: wgpu::Buffer,
    /// The measured record's points (`RecordPoint`), or one unused point.
    record: wgpu::Buffer,
    /// The chunk's tension histograms (tethered flight), or one unused word.
    tension_hist: wgpu::Buffer,
    /// The table's cells for the storage read path, or one unused cell.
    table: wgpu::Buffer,
    /// The work queue: the next trajectory to take, trajectories finished.
    queue: wgpu::Buffer,
    /// The trajectory each invocation flies (`NO_TRAJECTORY`: none yet).
    slot_traj: wgpu::Buffer,
}

impl GpuEngine {
    /// Compiles the kernels on `gpu`, reading the table as `table` says.
    pub fn new(gpu: Arc<Gpu>, table: TableRead) -> Result<Self> {
        let kernels = Kernels::new(&gpu, table)?;
        Ok(Self {
            gpu,
            kernels,
            chunk: None,
            steps_per_dispatch: None,
            target_dispatch_s: 0.2,
            table,
            slots: None,
            half_table: false,
        })
    }

    /// Opens a device (`want`) and compiles the kernels (exact texel loads).
    pub fn open(want: Want) -> Result<Self> {
        Self::new(Arc::new(Gpu::open(want)?), TableRead::Texels)
    }

    /// Texture format of the table: rgba32float, or rgba16float for the
    /// filtered path on adapters without FLOAT32_FILTERABLE.
    pub fn table_format(&self) -> wgpu::TextureFormat {
        if self.table == TableRead::Filtered && (self.half_table || !self.gpu.float32_filterable) {
            wgpu::TextureFormat::Rgba16Float
        } else {
            wgpu::TextureFormat::Rgba32Float
        }
    }

    /// Invocations per chunk when `slots` is not set: two workgroups per
    /// core of a CPU adapter (lavapipe runs a workgroup on one thread,
    /// eight invocations per SIMD group, one group after another; fewer
    /// invocations leave a core idle, more keep finished lanes waiting for
    /// their group), or about a data-centre GPU's resident threads
    /// (docs/performance.md, "Work queue").
    pub fn default_slots(&self) -> u32 {
        match self.gpu.info.device_type {
            wgpu::DeviceType::Cpu => {
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u32;
                cores * WORKGROUP * 2
            }
            _ => 1 << 18,
        }
    }

    /// Largest chunk the adapter's limits allow.
    pub fn max_chunk(&self) -> u32 {
        let l = &self.gpu.limits;
        let per = std::mem::size_of::<TrajState>()
            .max(std::mem::size_of::<TrajIn>())
            .max(4 * (crate::model::tether::TENSION_BINS + crate::model::vertical::ELEVATION_BINS))
            as u64;
        let by_binding = l.max_storage_buffer_binding_size / per;
        let by_buffer = l.max_buffer_size / per;
        let by_groups = l.max_compute_workgroups_per_dimension as u64
            * l.max_compute_workgroups_per_dimension as u64
            * WORKGROUP as u64;
        by_binding.min(by_buffer).min(by_groups).min(1 << 20) as u32
    }

    fn dispatch_size(&self, groups: u32) -> (u32, u32) {
        let max = self.gpu.limits.max_compute_workgroups_per_dimension.max(1);
        if groups <= max {
            (groups, 1)
        } else {
            (max, groups.div_ceil(max))
        }
    }

    fn wait(&self) -> Result<()> {
        self.gpu
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: None,
            })
            .map_err(|e| Error::GpuLost {
                message: format!("{}: {e}", self.gpu.describe()),
            })?;
        self.gpu.check()
    }

    fn read_back(&self, src: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let device = &self.gpu.device;
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
        self.gpu.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::Gpu {
                message: "readback was abandoned".into(),
            })?
            .map_err(|e| Error::Gpu {
                message: format!("readback failed: {e}"),
            })?;
        let bytes = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu {
                message: format!("readback failed: {e}"),
            })?
            .to_vec();
        staging.unmap();
        Ok(bytes)
    }

    fn bind_group(&self, b: &Buffers) -> wgpu::BindGroup {
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let mut entries = vec![
            entry(0, &b.params),
            entry(1, &b.traj_in),
            entry(2, &b.state),
            entry(3, &b.segments),
            wgpu::BindGroupEntry {
                binding: 4,
                resource: wgpu::BindingResource::TextureView(&b.texture),
            },
            entry(5, &b.traces),
            entry(7, &b.record),
            entry(8, &b.tension_hist),
            entry(9, &b.table),
            entry(10, &b.queue),
            entry(11, &b.slot_traj),
        ];
        if let Some(sampler) = &self.kernels.sampler {
            entries.push(wgpu::BindGroupEntry {
                binding: 6,
                resource: wgpu::BindingResource::Sampler(sampler),
            });
        }
        self.gpu
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("skysail bind group"),
                layout: &self.kernels.layout,
                entries: &entries,
            })
    }

    fn table_texture(&self, table: &crate::model::aero::Lookup<f32>) -> wgpu::TextureView {
        let [nb, ng, nv] = table.dims();
        let size = wgpu::Extent3d {
            width: nb as u32,
            height: ng as u32,
            depth_or_array_layers: nv as u32,
        };
        let texture = self.gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("aerodynamic table"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D3,
            format: self.table_format(),
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let (bytes, texel): (Vec<u8>, u32) = match self.table_format() {
            wgpu::TextureFormat::Rgba16Float => (
                table
                    .cells()
                    .iter()
                    .flatten()
                    .flat_map(|&x| f16_bits(x).to_le_bytes())
                    .collect(),
                8,
            ),
            _ => (bytemuck::cast_slice(table.cells()).to_vec(), 16),
        };
        self.gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(nb as u32 * texel),
                rows_per_image: Some(ng as u32),
            },
            size,
        );
        texture.create_view(&Default::default())
    }

    fn buffer_init(&self, label: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.gpu
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage,
            })
    }

    fn empty(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16),
            usage,
            mapped_at_creation: false,
        })
    }

    /// The table as the kernel's read path wants it: the texture (binding
    /// 4) and the cells' storage buffer (binding 9), one of them a
    /// placeholder; both placeholders without a table.
    fn table_bindings(
        &self,
        table: Option<&crate::model::aero::Lookup<f32>>,
    ) -> (wgpu::TextureView, wgpu::Buffer) {
        let storage = wgpu::BufferUsages::STORAGE;
        match table {
            Some(t) if self.table == TableRead::Storage => (
                self.unused_table(),
                self.buffer_init("table", bytemuck::cast_slice(t.cells()), storage),
            ),
            Some(t) => (self.table_texture(t), self.empty("table", 16, storage)),
            None => (self.unused_table(), self.empty("table", 16, storage)),
        }
    }

    /// Runs a utility kernel (`philox_check`, `table_probe`, `math_probe`) over `n`
    /// invocations with `io` as its read-write buffer; returns the buffer.
    fn utility(
        &self,
        pipeline: &wgpu::ComputePipeline,
        params: &Params,
        table: Option<&crate::model::aero::Lookup<f32>>,
        io: &[f32],
        n: u32,
    ) -> Result<Vec<f32>> {
        let (texture, cells) = self.table_bindings(table);
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let b = Buffers {
            params: self.buffer_init(
                "params",
                bytemuck::bytes_of(params),
                wgpu::BufferUsages::UNIFORM,
            ),
            traj_in: self.empty("traj_in", std::mem::size_of::<TrajIn>() as u64, storage),
            state: self.empty("state", std::mem::size_of::<TrajState>() as u64, storage),
            segments: self.empty("segments", 48, storage),
            texture,
            traces: self.buffer_init("io", bytemuck::cast_slice(io), storage),
            record: self.empty("record", 16, storage),
            tension_hist: self.empty("tension_hist", 16, storage),
            table: cells,
            queue: self.empty("queue", 16, storage),
            slot_traj: self.empty("slot_traj", 16, storage),
        };
        let bind = self.bind_group(&b);
        let mut enc = self.gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind, &[]);
            let (x, y) = self.dispatch_size(n.div_ceil(WORKGROUP));
            pass.dispatch_workgroups(x, y, 1);
        }
        self.gpu.queue.submit([enc.finish()]);
        self.wait()?;
        let bytes = self.read_back(&b.traces, io.len() as u64 * 4)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }

    /// A 2 x 2 x 2 table for the utility kernels that read none.
    fn unused_table(&self) -> wgpu::TextureView {
        self.gpu
            .device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("unused table"),
                size: wgpu::Extent3d {
                    width: 2,
                    height: 2,
                    depth_or_array_layers: 2,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: self.table_format(),
                usage: wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default())
    }

    /// The Philox outputs of counters (i, i % 4, 7 i, 0), i < n, under `key`,
    /// computed on the device.
    pub fn philox_stream(&self, key: [u32; 2], n: u32) -> Result<Vec<[u32; 4]>> {
        let params = Params {
            n_traj: n,
            key0: key[0],
            key1: key[1],
            ..Default::default()
        };
        let halves = self.utility(
            &self.kernels.philox,
            &params,
            None,
            &vec![0.0; 8 * n as usize],
            n,
        )?;
        Ok((0..n as usize)
            .map(|i| {
                std::array::from_fn(|j| {
                    halves[8 * i + 2 * j] as u32 | (halves[8 * i + 2 * j + 1] as u32) << 16
                })
            })
            .collect())
    }

    /// The device's twins of the model's own functions at `points` (x, y):
    /// sin x, cos x, ln |x|, atan2(y, x), wrap_pi(x), |(x, y)|.
    pub fn math_probe(&self, points: &[[f32; 2]]) -> Result<Vec<[f32; 6]>> {
        let n = points.len() as u32;
        let params = Params {
            n_traj: n,
            one: 1.0,
            ..Default::default()
        };
        let io: Vec<f32> = points
            .iter()
            .flat_map(|p| [p[0], p[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let out = self.utility(&self.kernels.math, &params, None, &io, n)?;
        Ok(out
            .chunks_exact(8)
            .map(|c| std::array::from_fn(|j| c[2 + j]))
            .collect())
    }

    /// The device's twins of the line's solve at `points` (span, rise, L0,
    /// chord, cos, tension) for a line of weight `w` (N/m), stiffness `ea`
    /// (N) and ground friction `mu_w` (N/m): the catenary's H, V, anchor
    /// tension, grounded length and radial stiffness, and the winch's
    /// `unstretched_for(chord, cos, tension)`.
    pub fn line_probe(
        &self,
        w: f32,
        ea: f32,
        mu_w: f32,
        points: &[[f32; 6]],
    ) -> Result<Vec<[f32; 6]>> {
        let n = points.len() as u32;
        let params = Params {
            n_traj: n,
            one: 1.0,
            t_weight: w,
            t_ea: ea,
            t_friction_w: mu_w,
            ..Default::default()
        };
        let io: Vec<f32> = points
            .iter()
            .flat_map(|p| p.iter().copied().chain([0.0; 10]))
            .collect();
        let out = self.utility(&self.kernels.line, &params, None, &io, n)?;
        Ok(out
            .chunks_exact(16)
            .map(|c| std::array::from_fn(|j| c[8 + j]))
            .collect())
    }

    /// The device's table lookups at `points` (hull angle rad, sail angle
    /// rad, airspeed m/s) for `plan`'s table at its flight density.
    pub fn table_probe(&self, plan: &Plan, points: &[[f32; 3]]) -> Result<Vec<[f32; 4]>> {
        let ctx = Context::<f32>::new(plan);
        let n = points.len() as u32;
        let params = Params {
            n_traj: n,
            ..Params::new(&ctx, 0)
        };
        let io: Vec<f32> = points
            .iter()
            .flat_map(|p| [p[0], p[1], p[2], 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        let out = self.utility(&self.kernels.probe, &params, Some(&ctx.table), &io, n)?;
        Ok((0..n as usize)
            .map(|i| {
                [
                    out[8 * i + 4],
                    out[8 * i + 5],
                    out[8 * i + 6],
                    out[8 * i + 7],
                ]
            })
            .collect())
    }

    fn run_inner(
        &self,
        plan: &Plan,
        traces: u32,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<RunOutput> {
        let t_setup = Instant::now();
        let ctx = Context::<f32>::new(plan);
        let base = Params::new(&ctx, traces);
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let (texture, table) = self.table_bindings(Some(&ctx.table));
        let segments = self.buffer_init(
            "segments",
            bytemuck::cast_slice::<Segment, u8>(&layout::segments(&ctx)),
            storage,
        );
        let rows = plan.steps() as u64 + 1;
        let trace_bytes = traces as u64 * rows * TRACE_WIDTH as u64 * 4;
        if trace_bytes > self.gpu.limits.max_storage_buffer_binding_size {
            return Err(Error::Gpu {
                message: format!(
                    "{traces} traces of {rows} steps need {trace_bytes} bytes, more than the adapter's \
                     storage binding limit of {} bytes; trace fewer trajectories",
                    self.gpu.limits.max_storage_buffer_binding_size
                ),
            });
        }
        let traces_buf = self.empty("traces", trace_bytes, storage);
        let hist_words = if ctx.tether.on {
            crate::model::tether::TENSION_BINS + crate::model::vertical::ELEVATION_BINS
        } else {
            0
        };
        let record_buf = if ctx.record.is_empty() {
            self.empty("record", 16, storage)
        } else {
            self.buffer_init("record", bytemuck::cast_slice(&ctx.record), storage)
        };
        let params_buf = self.empty(
            "params",
            std::mem::size_of::<Params>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        );
        self.wait()?;
        let mut timings = Timings {
            setup_s: t_setup.elapsed().as_secs_f64(),
            ..Default::default()
        };

        // Without a fixed chunk size, the first chunk measures the device's
        // speed and later chunks are sized so that one dispatch of the target
        // duration still covers MIN_STEPS_PER_DISPATCH steps: a slow adapter
        // then flies fewer trajectories at a time instead of one step per
        // dispatch (which would be state traffic, not integration).
        let max_chunk = self.max_chunk();
        let mut chunk = self.chunk.unwrap_or(FIRST_CHUNK).min(max_chunk).max(1);
        let steps = plan.steps();
        let every = ctx.control_every.max(1);
        let cap = match self.gpu.info.device_type {
            wgpu::DeviceType::Cpu => (LLVMPIPE_LOOP_LIMIT / loop_iterations_per_step(&ctx))
                .clamp(1, MAX_STEPS_PER_DISPATCH),
            _ => MAX_STEPS_PER_DISPATCH,
        };
        timings.steps_per_dispatch_cap = cap;
        let mut results = Vec::with_capacity(plan.trajectories as usize);
        let mut start = 0u32;
        while start < plan.trajectories {
            let n = chunk.min(plan.trajectories - start);
            let slots = self
                .slots
                .unwrap_or_else(|| self.default_slots())
                .clamp(1, n);
            let t_up = Instant::now();
            // Global ids: a shard flies a block of the run's ids.
            let first = plan.first_id + start;
            let consts: Vec<TrajectoryConsts<f32>> = (first..first + n)
                .into_par_iter()
                .map(|id| TrajectoryConsts::new(plan, id))
                .collect();
            let tin: Vec<TrajIn> = consts.iter().map(TrajIn::new).collect();
            let t_compile = Instant::now();
            let fly = self
                .kernels
                .fly(&self.gpu, Stages::of(&ctx, &tin, first < traces))?;
            let compile_s = t_compile.elapsed().as_secs_f64();
            timings.compile_s += compile_s;
            timings.slots = slots;
            let b = Buffers {
                params: params_buf.clone(),
                traj_in: self.buffer_init(
                    "traj_in",
                    bytemuck::cast_slice(&layout::to_columns(&tin)),
                    storage,
                ),
                state: self.empty(
                    "state",
                    n as u64 * std::mem::size_of::<TrajState>() as u64,
                    storage,
                ),
                segments: segments.clone(),
                texture: texture.clone(),
                traces: traces_buf.clone(),
                record: record_buf.clone(),
                tension_hist: self.empty(
                    "tension_hist",
                    hist_words as u64 * n as u64 * 4 + 16,
                    storage,
                ),
                table: table.clone(),
                queue: self.empty("queue", 16, storage),
                slot_traj: self.buffer_init(
                    "slot_traj",
                    bytemuck::cast_slice(&vec![NO_TRAJECTORY; slots as usize]),
                    storage,
                ),
            };
            let bind = self.bind_group(&b);
            timings.upload_s += t_up.elapsed().as_secs_f64() - compile_s;

            let t_run = Instant::now();
            let (x, y) = self.dispatch_size(slots.div_ceil(WORKGROUP));
            // A first short dispatch measures the speed; later ones aim at
            // the target time, within the adapter's cap.
            let mut per = self
                .steps_per_dispatch
                .unwrap_or_else(|| (200_000 / slots).clamp(1, 200))
                .clamp(1, cap);
            // Each invocation flies the queue's trajectories one after
            // another, taking the next at a control instant of the
            // dispatch's step count, so that every busy invocation is at a
            // control instant on the same step. Its trajectories then end
            // by the time the slowest of a slot's share could: a slot waits
            // under one control period between two of them.
            let bound = (n.div_ceil(slots) as u64 + 1) * (steps as u64 + every as u64);
            let mut g = 0u32;
            let mut reported = 0u64;
            loop {
                if g as u64 > bound {
                    return Err(Error::Gpu {
                        message: format!(
                            "the flight kernel on {} left trajectories unfinished after {g} steps",
                            self.gpu.describe()
                        ),
                    });
                }
                let g1 = g + per;
                let params = Params {
                    n_traj: n,
                    traj_offset: first,
                    step_begin: g,
                    step_end: g1,
                    n_slots: slots,
                    ..base
                };
                self.gpu
                    .queue
                    .write_buffer(&params_buf, 0, bytemuck::bytes_of(&params));
                let t0 = Instant::now();
                let mut enc = self.gpu.device.create_command_encoder(&Default::default());
                {
                    let mut pass = enc.begin_compute_pass(&Default::default());
                    pass.set_pipeline(&fly);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.dispatch_workgroups(x, y, 1);
                }
                self.gpu.queue.submit([enc.finish()]);
                let queue: Vec<u32> = bytemuck::pod_collect_to_vec(&self.read_back(&b.queue, 12)?);
                if queue[2] > 0 {
                    return Err(Error::Gpu {
                        message: format!(
                            "{} stopped {} invocations of the flight kernel before the last of a \
                             dispatch's {} steps (a driver's loop guard): results would be wrong",
                            self.gpu.describe(),
                            queue[2],
                            g1 - g
                        ),
                    });
                }
                timings.dispatches += 1;
                let took = t0.elapsed().as_secs_f64().max(1e-6);
                timings.longest_dispatch_s = timings.longest_dispatch_s.max(took);
                if self.steps_per_dispatch.is_none() {
                    let scale = (self.target_dispatch_s / took).clamp(0.25, 4.0);
                    per = ((g1 - g) as f64 * scale).round().clamp(1.0, cap as f64) as u32;
                }
                let done = queue[1] as u64;
                progress(done.saturating_sub(reported));
                reported = reported.max(done);
                g = g1;
                if done >= n as u64 {
                    break;
                }
            }
            timings.dispatch_s += t_run.elapsed().as_secs_f64();

            let t_read = Instant::now();
            let bytes =
                self.read_back(&b.state, n as u64 * std::mem::size_of::<TrajState>() as u64)?;
            let states: Vec<TrajState> =
                layout::from_columns(&bytemuck::pod_collect_to_vec(&bytes), n as usize);
            // The histograms in columns, as rows: trajectory i's at i * hist_words.
            let hist: Vec<u32> = if hist_words > 0 {
                let columns: Vec<u32> = bytemuck::pod_collect_to_vec(
                    &self.read_back(&b.tension_hist, hist_words as u64 * n as u64 * 4)?,
                );
                layout::transpose(&columns, hist_words, n as usize)
            } else {
                Vec::new()
            };
            for (i, st) in states.iter().enumerate() {
                let id = first + i as u32;
                let h = (hist_words > 0).then(|| &hist[i * hist_words..(i + 1) * hist_words]);
                let acc = st.accumulated(h, ctx.vertical.on);
                results.push(summarize(plan, id, &consts[i].draws, &acc));
            }
            timings.readback_s += t_read.elapsed().as_secs_f64();
            progress(n as u64 - reported);
            start += n;
            if self.chunk.is_none() {
                let rate = n as f64 * steps as f64 / t_run.elapsed().as_secs_f64().max(1e-6);
                let fit = rate * self.target_dispatch_s / MIN_STEPS_PER_DISPATCH as f64;
                chunk = (fit as u32).clamp(WORKGROUP * 16, max_chunk);
            }
        }

        let t_read = Instant::now();
        let mut out_traces = Vec::new();
        if traces > 0 {
            // The kernel works in the path's local frame (Context::origin).
            let origin = plan.path.waypoints[0];
            let tethered = plan.tether.is_some();
            let vertical = plan.vertical.is_some();
            let bytes = self.read_back(&traces_buf, trace_bytes)?;
            let f: &[f32] = bytemuck::cast_slice(&bytes);
            // Traced ids are global (below `traces`), so only a shard that
            // holds some of them has any.
            let end = traces.min(plan.first_id + plan.trajectories);
            for id in plan.first_id.min(end)..end {
                let r = &results[(id - plan.first_id) as usize];
                let n_rows = (r.flight_time_s / plan.mission.step_s).round() as usize + 1;
                let rows = (0..n_rows)
                    .map(|k| {
                        let v = &f[(id as usize * (steps as usize + 1) + k) * TRACE_WIDTH..]
                            [..TRACE_WIDTH];
                        TraceRow {
                            t_s: v[0] as f64 * plan.mission.step_s,
                            x_m: origin[0] + v[1] as f64,
                            y_m: origin[1] + v[2] as f64,
                            heading_deg: (crate::model::real::wrap_pi(v[3]) as f64).to_degrees(),
                            vx_mps: v[4] as f64,
                            vy_mps: v[5] as f64,
                            wind_x_mps: v[6] as f64,
                            wind_y_mps: v[7] as f64,
                            sail_deg: (v[8] as f64).to_degrees(),
                            f1_n: v[9] as f64,
                            f2_n: v[10] as f64,
                            cross_track_m: v[11] as f64,
                            tension_n: tethered.then_some(v[12] as f64),
                            line_length_m: tethered.then_some(v[13] as f64),
                            altitude_m: vertical.then_some(v[14] as f64),
                            elevation_deg: (vertical && tethered)
                                .then_some((v[15] as f64).to_degrees()),
                            free_lift_n: vertical.then_some(v[16] as f64),
                        }
                    })
                    .collect();
                out_traces.push((id, rows));
            }
        }
        timings.readback_s += t_read.elapsed().as_secs_f64();
        Ok(RunOutput {
            results,
            traces: out_traces,
            backend: self.backend().to_string(),
            adapter: self.adapter(),
            precision: Precision::F32,
            timings,
        })
    }
}

impl Engine for GpuEngine {
    fn backend(&self) -> &'static str {
        "gpu"
    }

    fn adapter(&self) -> String {
        match self.table {
            TableRead::Texels => self.gpu.describe(),
            t => format!("{}, {} table", self.gpu.describe(), t.name()),
        }
    }

    fn run(&self, plan: &Plan, traces: u32, progress: &(dyn Fn(u64) + Sync)) -> Result<RunOutput> {
        self.run_inner(plan, traces, progress)
    }
}

/// IEEE half-precision bits of `x`, rounded to nearest even (for the
/// rgba16float table of the filtered path).
pub fn f16_bits(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x007f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if man != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    if e <= 0 {
        if e < -10 {
            return sign;
        }
        // Subnormal: shift the implicit bit in and round.
        let m = man | 0x0080_0000;
        let shift = (14 - e) as u32;
        let half = 1u32 << (shift - 1);
        let rest = m & ((1 << shift) - 1);
        let mut h = m >> shift;
        if rest > half || (rest == half && h & 1 == 1) {
            h += 1;
        }
        return sign | h as u16;
    }
    let mut h = ((e as u32) << 10) | (man >> 13);
    let rest = man & 0x1fff;
    if rest > 0x1000 || (rest == 0x1000 && h & 1 == 1) {
        h += 1;
    }
    sign | h as u16
}

#[cfg(test)]
mod tests {
    use super::f16_bits;

    #[test]
    fn half_precision_bits() {
        assert_eq!(f16_bits(0.0), 0);
        assert_eq!(f16_bits(1.0), 0x3c00);
        assert_eq!(f16_bits(-2.0), 0xc000);
        assert_eq!(f16_bits(65504.0), 0x7bff);
        assert_eq!(f16_bits(1e6), 0x7c00);
        assert_eq!(f16_bits(0.333_333_34), 0x3555);
        assert_eq!(f16_bits(6.0e-8), 0x0001);
    }
}
