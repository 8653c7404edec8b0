//! Structures shared with the WGSL kernel, field for field and by the same
//! names (`shaders/common.wgsl`). Scalars only (no vec3, no implicit
//! padding), so the Rust and WGSL layouts agree by construction; sizes are
//! asserted here, and a test holds every field's name, offset and type to
//! the WGSL struct's through naga's layouter
//! (`gpu::rust_and_wgsl_structs_have_one_layout`).

use crate::error::{Error, Result};
use crate::model::control::Mode;
use crate::model::flight::{Accumulated, Context, Outcome, TrajectoryConsts};
use bytemuck::{Pod, Zeroable};

/// Uniform parameters of one dispatch.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Params {
    pub n_traj: u32,
    pub traj_offset: u32,
    pub step_begin: u32,
    pub step_end: u32,
    pub steps_total: u32,
    pub control_every: u32,
    pub n_segments: u32,
    pub trace_count: u32,
    pub key0: u32,
    pub key1: u32,
    pub nb: u32,
    pub ng: u32,
    pub nv: u32,
    pub mode: u32,
    /// Length of the path, m.
    pub total_length: f32,
    /// Half-width of the tracking-error window, m.
    pub window: f32,
    pub dt: f32,
    pub corridor: f32,
    pub turn_accel: f32,
    pub bound_x0: f32,
    pub bound_y0: f32,
    pub bound_x1: f32,
    pub bound_y1: f32,
    pub b0: f32,
    pub inv_db: f32,
    pub g0: f32,
    pub inv_dg: f32,
    pub v0: f32,
    pub inv_dv: f32,
    pub v_lo: f32,
    pub v_hi: f32,
    pub max_thrust: f32,
    pub min_thrust: f32,
    pub slew_per_period: f32,
    pub two_rho_area: f32,
    pub inv_efficiency: f32,
    pub q: f32,
    pub speed: f32,
    pub lookahead: f32,
    pub k_v: f32,
    pub max_force: f32,
    pub k_p: f32,
    pub k_d: f32,
    pub max_hull_angle: f32,
    pub sail_max: f32,
    pub sail_step: f32,
    pub soft_force: f32,
    /// 1.0, unknown to the shader compiler: keeps compensated sums from being simplified away.
    pub one: f32,
    pub max_yaw_rate: f32,
    pub max_yaw_accel: f32,
    pub abandon_steps: u32,
    /// Points of the measured record (0 for a parametric climate).
    pub record_len: u32,
    /// The tether (`TetherParams`; `tether_on` 0 for a free aerostat), its
    /// anchor's path in the segments buffer after the mission path's.
    pub tether_on: u32,
    pub t_arm: f32,
    pub t_height: f32,
    pub t_ea: f32,
    pub t_damping: f32,
    pub t_drag_k: f32,
    pub t_free_lift: f32,
    pub t_reel_max: f32,
    pub t_reel_step: f32,
    pub t_l_min: f32,
    pub t_l_max: f32,
    pub t_l_start: f32,
    pub t_efficiency: f32,
    pub t_regen: f32,
    pub anchor_first: u32,
    pub anchor_count: u32,
    pub anchor_speed: f32,
    /// The line's weight per length, N/m, and whether its altitude is the
    /// state's (`TetherParams::weight`, `vertical`).
    pub t_weight: f32,
    pub t_vertical: u32,
    /// The vertical balance (`VerticalParams`; `vertical_on` 0: pinned).
    pub vertical_on: u32,
    pub v_control: u32,
    pub v_drag_k: f32,
    pub v_lift: f32,
    pub v_target: f32,
    pub v_floor: f32,
    pub v_lift_min: f32,
    pub v_lift_max: f32,
    pub v_lift_step: f32,
    pub v_cost_raise: f32,
    pub v_k_p: f32,
    pub v_k_d: f32,
    pub t_ceiling_lift: f32,
    pub v_ff_gain: f32,
    pub v_deadband: f32,
    pub v_cost_lower: f32,
    pub v_band: f32,
    pub v_lead: f32,
    /// Invocations of the flight kernel (`fly`), each flying the chunk's
    /// trajectories one after another from the work queue.
    pub n_slots: u32,
    /// The ground friction's fall of tension along a grounded line, N/m
    /// (`TetherParams::friction_w`).
    pub t_friction_w: f32,
    /// 0, unknown to the shader compiler: `opaque` hides a value's algebra
    /// behind an integer operation with it.
    pub zero_bits: u32,
}
const _: () = assert!(std::mem::size_of::<Params>() == 368);

/// Per-trajectory constants: the wind's (`WindParams`), the body's
/// (`Body`) and the controller's that vary by trajectory.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct TrajIn {
    pub mean_speed: f32,
    pub from_rad: f32,
    pub drift_speed_a: f32,
    pub drift_speed_b: f32,
    pub drift_speed_sigma: f32,
    pub drift_dir_a: f32,
    pub drift_dir_b: f32,
    pub drift_dir_sigma: f32,
    pub turb_u_a: f32,
    pub turb_u_b: f32,
    pub turb_u_sigma: f32,
    pub phi0: f32,
    pub phi1: f32,
    pub phi2: f32,
    pub phi3: f32,
    pub chol0: f32,
    pub chol1: f32,
    pub chol2: f32,
    pub turb_v_gain: f32,
    pub gust_p: f32,
    pub gust_amplitude: f32,
    pub gust_duration: f32,
    pub mass_axial: f32,
    pub mass_lateral: f32,
    pub added_diff: f32,
    pub wind_axial: f32,
    pub wind_lateral: f32,
    pub inertia: f32,
    pub arm: f32,
    pub drag_scale: f32,
    pub yaw_damping: f32,
    pub control_mass: f32,
    pub force_ref: f32,
    /// Measured climate: the record point at or before the start
    /// (`NO_RECORD` for none) and the start's offset from it, s.
    pub record_start: u32,
    pub record_offset: f32,
    /// Vertical turbulence (`WindParams::phi_w`, `chol_w`, `turb_w_gain`).
    pub phi_w0: f32,
    pub phi_w1: f32,
    pub phi_w2: f32,
    pub phi_w3: f32,
    pub chol_w0: f32,
    pub chol_w1: f32,
    pub chol_w2: f32,
    pub turb_w_gain: f32,
    pub pad0: f32,
}
const _: () = assert!(std::mem::size_of::<TrajIn>() == 176);

/// Per-trajectory evolving state (`flight::Flight`), read back at the end
/// of a chunk; a Kahan sum is its sum and its compensation (`_c`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct TrajState {
    pub px: f32,
    pub py: f32,
    pub heading: f32,
    pub vx: f32,
    pub vy: f32,
    pub yaw_rate: f32,
    pub drift_speed: f32,
    pub drift_dir: f32,
    pub turb_u: f32,
    pub x1: f32,
    pub x2: f32,
    pub gust_t: f32,
    pub gust_amp: f32,
    pub w0x: f32,
    pub w0y: f32,
    pub sail: f32,
    pub f1: f32,
    pub f2: f32,
    pub seg: u32,
    pub saturated_steps: u32,
    pub mseg: u32,
    pub path_error: f32,
    pub p0: f32,
    pub wr0: f32,
    pub energy: f32,
    pub energy_c: f32,
    pub work: f32,
    pub work_c: f32,
    pub e2: f32,
    pub e2_c: f32,
    pub distance: f32,
    pub distance_c: f32,
    pub corridor_steps: u32,
    pub max_e: f32,
    pub progress: f32,
    pub fallback: u32,
    pub flown: u32,
    pub flags: u32,
    pub stall_mark: f32,
    pub stall_steps: u32,
    /// The stall's window (`StallWindow`): steps, saturated, at the
    /// drum's end, at a lift bound, with the sail at its limit alone.
    pub window_steps: u32,
    pub window_saturated: u32,
    pub window_drum_end: u32,
    pub window_lift_bound: u32,
    pub window_sail_bound: u32,
    /// Measured climate: the record point at or before the current time.
    pub record_j: u32,
    /// Tether: unstretched length, reel speed and command, tension, largest
    /// tension, smallest free-lift margin, slack steps, winch energy (Kahan).
    pub l0: f32,
    pub reel: f32,
    pub reel_cmd: f32,
    pub tension: f32,
    pub max_tension: f32,
    pub max_anchor: f32,
    pub max_grounded: f32,
    pub min_margin: f32,
    pub slack_steps: u32,
    pub winch_energy: f32,
    pub winch_energy_c: f32,
    /// Vertical balance: altitude and its rate, the vertical filter's
    /// states, the free lift and its command, the vertical wind, the
    /// line's elevation, and the accumulators of `Flight`.
    pub z: f32,
    pub vz: f32,
    pub z1: f32,
    pub z2: f32,
    pub lift: f32,
    pub lift_cmd: f32,
    pub wz0: f32,
    pub elevation: f32,
    pub alt_e2: f32,
    pub alt_e2_c: f32,
    pub max_alt_e: f32,
    pub min_alt: f32,
    pub min_elev: f32,
    pub max_elev: f32,
    pub min_lift: f32,
    pub max_lift: f32,
    pub buoyancy_energy: f32,
    pub buoyancy_energy_c: f32,
    pub lift_ff: f32,
    /// Arc length gained on steps that ended inside the corridor, m.
    pub covered: f32,
}
const _: () = assert!(std::mem::size_of::<TrajState>() == 308);

pub const FLAG_COMPLETED: u32 = 1;
pub const FLAG_BLOWN_OFF: u32 = 2;
pub const FLAG_NUMERICAL: u32 = 4;
/// Not an ending: the controls in force are thrust- or slew-limited.
pub const FLAG_SATURATED: u32 = 8;
/// Not an ending: the mission has been abandoned (the aerostat drifts).
pub const FLAG_ABANDONED: u32 = 16;
/// The tether's pull exceeded the free lift.
pub const FLAG_PULLED_DOWN: u32 = 32;
/// Not an ending: the buoyancy control's hold is awake (`Flight::hold_awake`).
pub const FLAG_HOLD_AWAKE: u32 = 64;

/// One path segment.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Segment {
    pub sx: f32,
    pub sy: f32,
    pub tx: f32,
    pub ty: f32,
    pub length: f32,
    pub s0: f32,
    pub turn_tangent: f32,
    pub turn_speed: f32,
    pub turn_curvature: f32,
    pub pad0: f32,
    pub pad1: f32,
    pub pad2: f32,
}
const _: () = assert!(std::mem::size_of::<Segment>() == 48);

/// Floats per trace row: step, x, y, heading (rad), vx, vy, wind x, wind y,
/// sail (rad), F1, F2, cross-track, tether tension, unstretched length,
/// altitude, line elevation (rad), free lift.
pub const TRACE_WIDTH: usize = 17;

impl Params {
    /// The parameters shared by every dispatch of a run.
    pub fn new(ctx: &Context<f32>, trace_count: u32) -> Self {
        let plan = ctx.plan;
        let t = &plan.table;
        let cp = crate::model::control::ControlParams::<f32>::new(
            &plan.gains,
            &TrajectoryConsts::<f32>::new(plan, 0).body,
            plan.design.sails.max_angle_rad,
            plan.design.sails.max_rate_rad_s,
            plan.design.engines.max_thrust_n,
            plan.mission.control_period_s,
        );
        let e = &ctx.engines;
        let key = plan.key();
        Self {
            steps_total: ctx.steps,
            control_every: ctx.control_every,
            n_segments: ctx.path.segments.len() as u32,
            trace_count,
            key0: key[0],
            key1: key[1],
            nb: t.beta.n as u32,
            ng: t.gamma.n as u32,
            nv: t.speed.n as u32,
            mode: match plan.gains.mode {
                Mode::Engines => 0,
                Mode::Sail => 1,
                Mode::Combined => 2,
            },
            dt: ctx.dt,
            corridor: ctx.path.corridor,
            turn_accel: ctx.path.turn_accel,

            max_yaw_rate: cp.max_yaw_rate,
            max_yaw_accel: cp.max_yaw_accel,
            abandon_steps: ctx.abandon_steps,
            record_len: ctx.record.len() as u32,
            tether_on: ctx.tether.on as u32,
            t_arm: ctx.tether.arm,
            t_height: ctx.tether.height,
            t_ea: ctx.tether.ea,
            t_damping: ctx.tether.damping,
            t_drag_k: ctx.tether.drag_k,
            t_free_lift: ctx.tether.free_lift,
            t_reel_max: ctx.tether.reel_max,
            t_reel_step: ctx.tether.reel_step,
            t_l_min: ctx.tether.l_min,
            t_l_max: ctx.tether.l_max,
            t_l_start: ctx.tether.l_start,
            t_efficiency: ctx.tether.efficiency,
            t_regen: ctx.tether.regen,
            anchor_first: ctx.path.segments.len() as u32,
            anchor_count: ctx.tether.anchor.len() as u32,
            anchor_speed: ctx.tether.anchor_speed,
            t_weight: ctx.tether.weight,
            t_friction_w: ctx.tether.friction_w,
            t_vertical: ctx.tether.vertical as u32,
            vertical_on: ctx.vertical.on as u32,
            v_control: ctx.vertical.control as u32,
            v_drag_k: ctx.vertical.drag_k,
            v_lift: ctx.vertical.lift,
            v_target: ctx.vertical.target,
            v_floor: ctx.vertical.floor,
            v_lift_min: ctx.vertical.lift_min,
            v_lift_max: ctx.vertical.lift_max,
            v_lift_step: ctx.vertical.lift_step,
            v_cost_raise: ctx.vertical.cost_raise,
            v_k_p: ctx.vertical.k_p,
            v_k_d: ctx.vertical.k_d,
            t_ceiling_lift: ctx.tether.ceiling_lift,
            v_ff_gain: ctx.vertical.ff_gain,
            v_deadband: ctx.vertical.deadband,
            v_cost_lower: ctx.vertical.cost_lower,
            v_band: ctx.vertical.band,
            v_lead: ctx.vertical.lead,
            window: ctx.path.window,
            total_length: ctx.path.total_length,
            bound_x0: ctx.bounds[0],
            bound_y0: ctx.bounds[1],
            bound_x1: ctx.bounds[2],
            bound_y1: ctx.bounds[3],
            b0: t.beta.start as f32,
            inv_db: (1.0 / t.beta.step) as f32,
            g0: t.gamma.start as f32,
            inv_dg: (1.0 / t.gamma.step) as f32,
            v0: t.speed.start as f32,
            inv_dv: (1.0 / t.speed.step) as f32,
            v_lo: t.speed.start as f32,
            v_hi: t.speed.end() as f32,
            max_thrust: e.max_thrust,
            min_thrust: e.min_thrust,
            slew_per_period: e.slew_per_period,
            two_rho_area: e.two_rho_area,
            inv_efficiency: e.inv_efficiency,
            q: cp.q,
            speed: cp.speed,
            lookahead: cp.lookahead,
            k_v: cp.k_v,
            max_force: cp.max_force,
            k_p: cp.k_p,
            k_d: cp.k_d,
            max_hull_angle: cp.max_hull_angle,
            sail_max: cp.sail_max,
            sail_step: cp.sail_step,
            soft_force: cp.soft_force,
            one: 1.0,
            ..Default::default()
        }
    }
}

impl TrajIn {
    pub fn new(tc: &TrajectoryConsts<f32>) -> Self {
        let w = &tc.wind;
        let b = &tc.body;
        Self {
            mean_speed: w.mean_speed,
            from_rad: w.from_rad,
            drift_speed_a: w.drift_speed_a,
            drift_speed_b: w.drift_speed_b,
            drift_speed_sigma: w.drift_speed_sigma,
            drift_dir_a: w.drift_dir_a,
            drift_dir_b: w.drift_dir_b,
            drift_dir_sigma: w.drift_dir_sigma,
            turb_u_a: w.turb_u_a,
            turb_u_b: w.turb_u_b,
            turb_u_sigma: w.turb_u_sigma,
            phi0: w.phi[0],
            phi1: w.phi[1],
            phi2: w.phi[2],
            phi3: w.phi[3],
            chol0: w.chol[0],
            chol1: w.chol[1],
            chol2: w.chol[2],
            turb_v_gain: w.turb_v_gain,
            gust_p: w.gust_p,
            gust_amplitude: w.gust_amplitude,
            gust_duration: w.gust_duration,
            mass_axial: b.mass_axial,
            mass_lateral: b.mass_lateral,
            added_diff: b.added_diff,
            wind_axial: b.wind_axial,
            wind_lateral: b.wind_lateral,
            inertia: b.inertia,
            arm: b.arm,
            drag_scale: b.drag_scale,
            yaw_damping: b.yaw_damping,
            control_mass: tc.control.mass,
            force_ref: tc.control.force_ref,
            record_start: w.record_start,
            record_offset: w.record_offset,
            phi_w0: w.phi_w[0],
            phi_w1: w.phi_w[1],
            phi_w2: w.phi_w[2],
            phi_w3: w.phi_w[3],
            chol_w0: w.chol_w[0],
            chol_w1: w.chol_w[1],
            chol_w2: w.chol_w[2],
            turb_w_gain: w.turb_w_gain,
            pad0: 0.0,
        }
    }
}

impl TrajState {
    /// The accumulators the CPU turns into metrics; `hist` is the
    /// trajectory's tension histogram, then its elevation histogram, when
    /// the design is tethered; `vertical` whether the vertical balance is on.
    pub fn accumulated(&self, hist: Option<&[u32]>, vertical: bool) -> Accumulated {
        use crate::model::tether::TENSION_BINS;
        Accumulated {
            energy_j: self.energy as f64,
            work_j: self.work as f64,
            e2: self.e2 as f64,
            distance_m: self.distance as f64,
            in_corridor_steps: self.corridor_steps,
            max_e: self.max_e as f64,
            progress_m: self.progress as f64,
            covered_m: self.covered as f64,
            fallback: self.fallback,
            saturated_steps: self.saturated_steps,
            flown: self.flown,
            outcome: if self.flags & FLAG_NUMERICAL != 0 {
                Outcome::Numerical
            } else if self.flags & FLAG_PULLED_DOWN != 0 {
                Outcome::PulledDown
            } else if self.flags & FLAG_BLOWN_OFF != 0 {
                Outcome::BlownOff
            } else if self.flags & FLAG_COMPLETED != 0 {
                Outcome::Completed
            } else {
                Outcome::TimedOut
            },
            stall: crate::model::result::StallWindow {
                steps: self.window_steps,
                saturated: self.window_saturated,
                drum_end: self.window_drum_end,
                lift_bound: self.window_lift_bound,
                sail_bound: self.window_sail_bound,
            },
            tether: hist.map(|h| crate::model::flight::TetherAccumulated {
                winch_energy_j: self.winch_energy as f64,
                max_tension_n: self.max_tension as f64,
                max_anchor_tension_n: self.max_anchor as f64,
                max_grounded_m: self.max_grounded as f64,
                p99_tension_n: crate::model::tether::tension_quantile(
                    &h[..TENSION_BINS],
                    self.flown,
                    0.99,
                ),
                slack_steps: self.slack_steps,
                min_margin_n: self.min_margin as f64,
            }),
            vertical: vertical.then(|| crate::model::flight::VerticalAccumulated {
                alt_e2: self.alt_e2 as f64,
                max_alt_error_m: self.max_alt_e as f64,
                min_altitude_m: self.min_alt as f64,
                elevation_deg: hist.map(|h| {
                    [
                        (self.min_elev as f64).to_degrees(),
                        crate::model::vertical::elevation_quantile(&h[TENSION_BINS..], 0.5),
                        (self.max_elev as f64).to_degrees(),
                    ]
                }),
                min_free_lift_n: self.min_lift as f64,
                max_free_lift_n: self.max_lift as f64,
                buoyancy_energy_j: self.buoyancy_energy as f64,
            }),
        }
    }
}

/// The path segments for the storage buffer.
/// The mission path's segments, then the tether anchor's.
pub fn segments(ctx: &Context<f32>) -> Vec<Segment> {
    let path = ctx.path.segments.iter().map(|s| Segment {
        sx: s.start.x,
        sy: s.start.y,
        tx: s.tangent.x,
        ty: s.tangent.y,
        length: s.length,
        s0: s.s0,
        turn_tangent: s.turn_tangent,
        turn_speed: s.turn_speed,
        turn_curvature: s.turn_curvature,
        ..Default::default()
    });
    let anchor = ctx.tether.anchor.iter().map(|a| Segment {
        sx: a.start.x,
        sy: a.start.y,
        tx: a.tangent.x,
        ty: a.tangent.y,
        length: a.length,
        s0: a.s0,
        ..Default::default()
    });
    path.chain(anchor).collect()
}

/// The per-trajectory buffers (`traj_in`, `traj_state`, the line's
/// histograms) are kept in columns, structure of arrays: word `k` of
/// trajectory `i` of a chunk of `n` at `k * n + i`, so that neighbouring
/// invocations read and write neighbouring words. `words`, `rows` rows of
/// `cols` words each, transposed: the columns of rows, or the rows of
/// columns.
pub fn transpose(words: &[u32], rows: usize, cols: usize) -> Vec<u32> {
    let mut out = vec![0u32; rows * cols];
    for (i, row) in words.chunks_exact(cols).enumerate() {
        for (k, &w) in row.iter().enumerate() {
            out[k * rows + i] = w;
        }
    }
    out
}

/// `rows` as columns.
pub fn to_columns<T: Pod>(rows: &[T]) -> Vec<u32> {
    transpose(
        bytemuck::cast_slice(rows),
        rows.len(),
        std::mem::size_of::<T>() / 4,
    )
}

/// The rows of `n` structs kept as columns (the inverse of `to_columns`).
pub fn from_columns<T: Pod>(words: &[u32], n: usize) -> Vec<T> {
    bytemuck::pod_collect_to_vec(&transpose(words, std::mem::size_of::<T>() / 4, n))
}

/// WGSL functions that read struct `name` of the kernel `source` from the
/// columns of the `array<u32>` buffer `buffer` (`load_<buffer>(i)`) and,
/// where `writable`, write it back (`store_<buffer>(i, v)`), one line per
/// field in the struct's order (the order `to_columns` keeps), for a chunk
/// of `P.n_traj` trajectories. The struct's fields must all be f32 or u32,
/// as every struct shared with the kernel's host is.
pub fn column_accessors(source: &str, name: &str, buffer: &str, writable: bool) -> Result<String> {
    let bad = |what: String| Error::Gpu {
        message: format!("kernel source: struct {name}: {what}"),
    };
    let open = format!("struct {name} {{");
    let start = source.find(&open).ok_or_else(|| bad("not found".into()))? + open.len();
    let body = &source[start..];
    let body = &body[..body.find('}').ok_or_else(|| bad("not closed".into()))?];
    let mut fields = Vec::new();
    for line in body
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("//"))
    {
        let (field, ty) = line
            .trim_end_matches(',')
            .split_once(':')
            .ok_or_else(|| bad(format!("cannot read the field `{line}`")))?;
        let ty = ty.trim();
        if ty != "f32" && ty != "u32" {
            return Err(bad(format!(
                "field {} is {ty}, not f32 or u32",
                field.trim()
            )));
        }
        fields.push((field.trim(), ty));
    }
    let (mut loads, mut stores) = (String::new(), String::new());
    for (k, (field, ty)) in fields.iter().enumerate() {
        let word = format!("{buffer}[{k}u * P.n_traj + i]");
        let (read, written) = match *ty {
            "f32" => (
                format!("bitcast<f32>({word})"),
                format!("bitcast<u32>(v.{field})"),
            ),
            _ => (word.clone(), format!("v.{field}")),
        };
        loads += &format!("    v.{field} = {read};\n");
        stores += &format!("    {word} = {written};\n");
    }
    let mut out = format!(
        "\n// {name} in the columns of {buffer} (generated from the struct's fields).\n\
         fn load_{buffer}(i: u32) -> {name} {{\n    var v: {name};\n{loads}    return v;\n}}\n"
    );
    if writable {
        out += &format!("\nfn store_{buffer}(i: u32, v: {name}) {{\n{stores}}}\n");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_hold_word_k_of_trajectory_i_at_k_n_plus_i_and_read_back() {
        let rows: Vec<TrajState> = (0..5u32)
            .map(|i| TrajState {
                px: i as f32 + 0.5,
                flown: 100 + i,
                covered: -(i as f32),
                ..Default::default()
            })
            .collect();
        let words = to_columns(&rows);
        let n = rows.len();
        assert_eq!(words.len(), n * std::mem::size_of::<TrajState>() / 4);
        for (i, w) in words[..n].iter().enumerate() {
            assert_eq!(*w, (i as f32 + 0.5).to_bits());
        }
        let back: Vec<TrajState> = from_columns(&words, n);
        for (a, b) in rows.iter().zip(&back) {
            assert_eq!(bytemuck::bytes_of(a), bytemuck::bytes_of(b));
        }
    }

    #[test]
    fn column_accessors_cover_every_field_and_refuse_others() {
        let src = "struct S {\n    a: f32,\n    // a note\n    b: u32,\n}\n";
        let wgsl = column_accessors(src, "S", "buf", true).unwrap();
        assert!(wgsl.contains("v.a = bitcast<f32>(buf[0u * P.n_traj + i]);"));
        assert!(wgsl.contains("v.b = buf[1u * P.n_traj + i];"));
        assert!(wgsl.contains("buf[0u * P.n_traj + i] = bitcast<u32>(v.a);"));
        assert!(!column_accessors(src, "S", "buf", false)
            .unwrap()
            .contains("store_buf"));
        let e = column_accessors("struct S {\n    a: vec2<f32>,\n}\n", "S", "buf", true);
        assert!(e.unwrap_err().to_string().contains("field a is vec2<f32>"));
        assert!(column_accessors(src, "T", "buf", true).is_err());
    }
}
