// Shared declarations of the flight kernel: the uniform parameters, the
// per-trajectory buffers, and the small numeric helpers that mirror
// src/model/real.rs. Layouts match src/engine/gpu/layout.rs field for field.

struct Params {
    n_traj: u32,
    traj_offset: u32,
    step_begin: u32,
    step_end: u32,
    steps_total: u32,
    control_every: u32,
    n_segments: u32,
    trace_count: u32,
    key0: u32,
    key1: u32,
    nb: u32,
    ng: u32,
    nv: u32,
    mode: u32,
    total_length: f32,
    window: f32,
    dt: f32,
    corridor: f32,
    turn_accel: f32,
    bound_x0: f32,
    bound_y0: f32,
    bound_x1: f32,
    bound_y1: f32,
    b0: f32,
    inv_db: f32,
    g0: f32,
    inv_dg: f32,
    v0: f32,
    inv_dv: f32,
    v_lo: f32,
    v_hi: f32,
    max_thrust: f32,
    min_thrust: f32,
    slew_per_period: f32,
    two_rho_area: f32,
    inv_efficiency: f32,
    q: f32,
    speed: f32,
    lookahead: f32,
    k_v: f32,
    max_force: f32,
    k_p: f32,
    k_d: f32,
    max_hull_angle: f32,
    sail_max: f32,
    sail_step: f32,
    soft_force: f32,
    one: f32,
    max_yaw_rate: f32,
    max_yaw_accel: f32,
    abandon_steps: u32,
    record_len: u32,
    tether_on: u32,
    t_arm: f32,
    t_height: f32,
    t_ea: f32,
    t_damping: f32,
    t_drag_k: f32,
    t_free_lift: f32,
    t_reel_max: f32,
    t_reel_step: f32,
    t_l_min: f32,
    t_l_max: f32,
    t_l_start: f32,
    t_efficiency: f32,
    t_regen: f32,
    anchor_first: u32,
    anchor_count: u32,
    anchor_speed: f32,
    t_weight: f32,
    t_vertical: u32,
    vertical_on: u32,
    v_control: u32,
    v_drag_k: f32,
    v_lift: f32,
    v_target: f32,
    v_floor: f32,
    v_lift_min: f32,
    v_lift_max: f32,
    v_lift_step: f32,
    v_cost_raise: f32,
    v_k_p: f32,
    v_k_d: f32,
    t_ceiling_lift: f32,
    v_ff_gain: f32,
    v_deadband: f32,
    v_cost_lower: f32,
    v_band: f32,
    v_lead: f32,
    n_slots: u32,
    t_friction_w: f32,
    zero_bits: u32,
}

// Per-trajectory constants (TrajectoryConsts in src/model/flight/mod.rs).
struct TrajIn {
    mean_speed: f32,
    from_rad: f32,
    drift_speed_a: f32,
    drift_speed_b: f32,
    drift_speed_sigma: f32,
    drift_dir_a: f32,
    drift_dir_b: f32,
    drift_dir_sigma: f32,
    turb_u_a: f32,
    turb_u_b: f32,
    turb_u_sigma: f32,
    phi0: f32,
    phi1: f32,
    phi2: f32,
    phi3: f32,
    chol0: f32,
    chol1: f32,
    chol2: f32,
    turb_v_gain: f32,
    gust_p: f32,
    gust_amplitude: f32,
    gust_duration: f32,
    mass_axial: f32,
    mass_lateral: f32,
    added_diff: f32,
    wind_axial: f32,
    wind_lateral: f32,
    inertia: f32,
    arm: f32,
    drag_scale: f32,
    yaw_damping: f32,
    control_mass: f32,
    force_ref: f32,
    record_start: u32,
    record_offset: f32,
    phi_w0: f32,
    phi_w1: f32,
    phi_w2: f32,
    phi_w3: f32,
    chol_w0: f32,
    chol_w1: f32,
    chol_w2: f32,
    turb_w_gain: f32,
    pad0: f32,
}

// The evolving state of one trajectory (Flight in src/model/flight/mod.rs).
struct TrajState {
    px: f32,
    py: f32,
    heading: f32,
    vx: f32,
    vy: f32,
    yaw_rate: f32,
    drift_speed: f32,
    drift_dir: f32,
    turb_u: f32,
    x1: f32,
    x2: f32,
    gust_t: f32,
    gust_amp: f32,
    w0x: f32,
    w0y: f32,
    sail: f32,
    f1: f32,
    f2: f32,
    seg: u32,
    saturated_steps: u32,
    mseg: u32,
    path_error: f32,
    p0: f32,
    wr0: f32,
    energy: f32,
    energy_c: f32,
    work: f32,
    work_c: f32,
    e2: f32,
    e2_c: f32,
    distance: f32,
    distance_c: f32,
    corridor_steps: u32,
    max_e: f32,
    progress: f32,
    fallback: u32,
    flown: u32,
    flags: u32,
    stall_mark: f32,
    stall_steps: u32,
    window_steps: u32,
    window_saturated: u32,
    window_drum_end: u32,
    window_lift_bound: u32,
    window_sail_bound: u32,
    record_j: u32,
    l0: f32,
    reel: f32,
    reel_cmd: f32,
    tension: f32,
    max_tension: f32,
    max_anchor: f32,
    max_grounded: f32,
    min_margin: f32,
    slack_steps: u32,
    winch_energy: f32,
    winch_energy_c: f32,
    z: f32,
    vz: f32,
    z1: f32,
    z2: f32,
    lift: f32,
    lift_cmd: f32,
    wz0: f32,
    elevation: f32,
    alt_e2: f32,
    alt_e2_c: f32,
    max_alt_e: f32,
    min_alt: f32,
    min_elev: f32,
    max_elev: f32,
    min_lift: f32,
    max_lift: f32,
    buoyancy_energy: f32,
    buoyancy_energy_c: f32,
    lift_ff: f32,
    covered: f32,
}

struct Segment {
    sx: f32,
    sy: f32,
    tx: f32,
    ty: f32,
    length: f32,
    s0: f32,
    turn_tangent: f32,
    turn_speed: f32,
    turn_curvature: f32,
    pad0: f32,
    pad1: f32,
    pad2: f32,
}

@group(0) @binding(0) var<uniform> P: Params;
// The chunk's trajectories' constants and states in columns (structure of
// arrays: word k of trajectory i at k * n_traj + i, so that neighbouring
// invocations read neighbouring words), read and written through
// load_traj_in, load_traj_state and store_traj_state, which the host
// generates from the structs' fields (layout::column_accessors).
@group(0) @binding(1) var<storage, read> traj_in: array<u32>;
@group(0) @binding(2) var<storage, read_write> traj_state: array<u32>;
@group(0) @binding(3) var<storage, read> segments: array<Segment>;
@group(0) @binding(4) var table_tex: texture_3d<f32>;
@group(0) @binding(5) var<storage, read_write> traces: array<f32>;
// The measured record: (time hi, time lo, wind x, wind y) per point
// (RecordPoint in src/model/wind/generator.rs).
@group(0) @binding(7) var<storage, read> wind_record: array<vec4<f32>>;
// Tethered flight: each trajectory's tension histogram (TENSION_BINS step
// counts) then its elevation histogram (ELEVATION_BINS), in columns as the
// states are: bin b of trajectory i at b * n_traj + i.
@group(0) @binding(8) var<storage, read_write> tension_hist: array<u32>;

// The work queue of the flight kernel: the next trajectory of the chunk to
// take, how many have finished, and how many invocations stopped before
// the dispatch's last step (a driver's loop guard; the host's error); and
// the trajectory each invocation flies.
struct Queue {
    next: atomic<u32>,
    done: atomic<u32>,
    cut: atomic<u32>,
}
@group(0) @binding(10) var<storage, read_write> queue: Queue;
@group(0) @binding(11) var<storage, read_write> slot_traj: array<u32>;

// The stages a flight pipeline keeps (Stages in src/engine/gpu/kernels.rs): the
// host sets each from the run, and the driver's compiler removes the code
// of a stage set false, so a free flight runs no tether, vertical, measured
// record or gust code at all, and a run that keeps no traces writes none.
// Each stands alone in its `if` (naga turns `STAGE && x` into a branch on
// a variable, which the check of the specialised module cannot fold).
override TETHER: bool;
override VERTICAL: bool;
override BUOYANCY: bool;
override RECORD: bool;
override GUSTS: bool;
override TRACES: bool;

const PI: f32 = 3.1415927;
const TWO_PI: f32 = 6.2831855;
const HALF_PI: f32 = 1.5707964;
const INV_TWO_PI: f32 = 0.15915494;

const FLAG_COMPLETED: u32 = 1u;
const FLAG_BLOWN_OFF: u32 = 2u;
const FLAG_NUMERICAL: u32 = 4u;
// Not an ending: the controls in force are thrust- or slew-limited.
const FLAG_SATURATED: u32 = 8u;
// Not an ending: the mission has been abandoned (the aerostat drifts).
const FLAG_ABANDONED: u32 = 16u;
// The tether's pull exceeded the free lift (an ending after the step that
// did it, which is flown and traced).
const FLAG_PULLED_DOWN: u32 = 32u;
// Not an ending: the buoyancy control's hold is awake (Flight::hold_awake).
const FLAG_HOLD_AWAKE: u32 = 64u;
// Any ending.
const FLAG_ENDED: u32 = 39u;
const ABANDON_GAIN_M: f32 = 10.0;
// A trajectory that stopped before its last step (blown off or numerical:
// not traced further).
const FLAG_STOPPED: u32 = 6u;

const MODE_ENGINES: u32 = 0u;
const MODE_SAIL: u32 = 1u;
const MODE_COMBINED: u32 = 2u;

fn wrap_pi(a: f32) -> f32 {
    return a - TWO_PI * floor((a + PI) * INV_TWO_PI);
}

fn fast_atan2(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    let hi = max(max(ax, ay), 1e-30);
    let a = min(ax, ay) / hi;
    let s = a * a;
    var r = a * (0.999866 + s * (-0.3302995 + s * (0.180141 + s * (-0.085133 + s * 0.0208351))));
    if (ay > ax) {
        r = HALF_PI - r;
    }
    if (x < 0.0) {
        r = PI - r;
    }
    if (y < 0.0) {
        return -r;
    }
    return r;
}

// Twin of `real::sin_cos_f32`: (sin x, cos x) by the same operations, so
// both backends share the model's own sine and cosine (WGSL's built-ins
// are not correctly rounded and differ between drivers). Reduction about
// the nearest k pi/2 with pi/2 in three parts (Cody & Waite), Cephes'
// minimax polynomials, the quadrant k mod 4 choosing and signing them.
fn sin_cos_f32(x: f32) -> vec2<f32> {
    let y = x * 0.6366197723675814 + 0.5;
    let k = i32(floor(y));
    let kf = f32(k);
    let r = ((x - kf * 1.5703125) - kf * 4.837513e-4) - kf * 7.54979e-8;
    let z = r * r;
    let sr = r + r * z * (-1.6666655e-1 + z * (8.332161e-3 + z * -1.9515296e-4));
    let cr = 1.0 - 0.5 * z + z * z * (4.1666646e-2 + z * (-1.3887316e-3 + z * 2.4433157e-5));
    let q = k & 3;
    var ss = sr;
    var cc = cr;
    if ((q & 1) == 1) {
        ss = cr;
        cc = sr;
    }
    if ((q & 2) == 2) {
        ss = -ss;
    }
    if (((q + 1) & 2) == 2) {
        cc = -cc;
    }
    return vec2<f32>(ss, cc);
}

// Twin of `real::ln_f32`: the natural logarithm of a positive normal
// number, x = 2^e m with m in [sqrt(1/2), sqrt(2)) from the bits and
// Cephes' `logf` polynomial for ln(1 + f), ln 2 in two parts.
fn ln_f32(x: f32) -> f32 {
    let bits = bitcast<u32>(x);
    var e = i32((bits >> 23u) & 0xffu) - 126;
    let m = bitcast<f32>((bits & 0x807fffffu) | 0x3f000000u);
    var f = m - 1.0;
    if (m < 0.7071067811865476) {
        e = e - 1;
        f = m + m - 1.0;
    }
    let z = f * f;
    let p = ((((((((7.0376836e-2 * f - 1.151461e-1) * f + 1.1676999e-1) * f
        - 1.2420141e-1) * f + 1.4249323e-1) * f - 1.6668058e-1) * f + 2.0000715e-1) * f
        - 2.4999994e-1) * f + 3.333333e-1) * f * z;
    let ef = f32(e);
    let yy = p + -2.1219444e-4 * ef - 0.5 * z;
    return f + yy + 0.6933594 * ef;
}

// Twin of `V2::from_angle`.
fn from_angle(a: f32) -> vec2<f32> {
    let sc = sin_cos_f32(a);
    return vec2<f32>(sc.y, sc.x);
}

fn perp(v: vec2<f32>) -> vec2<f32> {
    return vec2<f32>(-v.y, v.x);
}

fn dot2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.x + a.y * b.y;
}

fn cross2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.y - a.y * b.x;
}

fn norm2(v: vec2<f32>) -> f32 {
    return sqrt(dot2(v, v));
}

fn angle2(v: vec2<f32>) -> f32 {
    return fast_atan2(v.y, v.x);
}

// x as computed. The product with P.one (1.0 at run time) hides x's
// algebra from the driver's optimiser, whose rewrites are exact in real
// numbers but not in f32 (sqrt(a) * sqrt(a) -> a, a * b + a * c ->
// a * (b + c), re-association of constants): the kernel would part from the
// CPU's bits where one applies. Placed where a rewrite was found
// (tests/suite/gpu.rs: per_trajectory_agreement_of_gpu_and_cpu).
fn kept(x: f32) -> f32 {
    return x * P.one;
}

// x, through an integer operation with P.zero_bits (0, unknown to the
// compiler): unlike `kept`, whose multiplication by P.one joins a chain of
// products that the driver may still regroup with a constant, no float
// algebra reaches through it.
fn opaque(x: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) ^ P.zero_bits);
}

// Kahan-compensated add: returns (sum, compensation). `kept` on the sum
// stops the optimiser from reducing (t - sum) - y to zero; on y, from
// reaching into the last add's compensation where one sum takes several
// terms a step (the energy: the winch's, the buoyancy's and the engines').
fn kahan_add(sum: f32, comp: f32, x: f32) -> vec2<f32> {
    let y = kept(x - comp);
    let t = kept(sum + y);
    return vec2<f32>(t, (t - sum) - y);
}
