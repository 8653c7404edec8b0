//! The per-step wind generator: drift, Dryden turbulence and gusts.
//!
//! The wind is sampled at step boundaries t_k = k dt (the integrator
//! interpolates linearly inside a step). Step k draws its random numbers from
//! Philox counters (trajectory, stream, k, 0), so the history is a pure
//! function of the seed and the trajectory index. `wind_init`, `wind_step`
//! and `wind_vector` are the twins of the WGSL functions of the same names.

use super::climate::TrajectoryWind;
use super::philox::{self, stream};
use crate::model::num::{lanes, Num};
use crate::model::real::{fast_atan2, Real, V2};

lanes! {
/// Per-trajectory wind constants in the working precision.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindParams<T: Num> {
    pub mean_speed: T,
    /// Unit vector the mean wind blows towards (global frame).
    pub from_rad: T,
    pub drift_speed_a: T,
    pub drift_speed_b: T,
    pub drift_speed_sigma: T,
    pub drift_dir_a: T,
    pub drift_dir_b: T,
    pub drift_dir_sigma: T,
    pub turb_u_a: T,
    pub turb_u_b: T,
    pub turb_u_sigma: T,
    pub phi: [T; 4],
    pub chol: [T; 3],
    pub turb_v_gain: T,
    /// Vertical Dryden turbulence (`TrajectoryWind::turb_w_phi`), drawn
    /// only with the vertical balance on.
    pub phi_w: [T; 4],
    pub chol_w: [T; 3],
    pub turb_w_gain: T,
    pub gust_p: T,
    pub gust_amplitude: T,
    pub gust_duration: T,
    pub dt: T,
    /// Measured climate: the record point at or before the start
    /// (`NO_RECORD` for a parametric climate) and the start's offset from
    /// it, s.
    pub record_start: T::Each<u32>,
    pub record_offset: T,
}
}

/// `WindParams::record_start` of a parametric climate.
pub const NO_RECORD: u32 = u32::MAX;

impl<R: Real> WindParams<R> {
    pub fn new(w: &TrajectoryWind, dt: f64) -> Self {
        let c = R::c;
        Self {
            mean_speed: c(w.mean_speed_mps),
            from_rad: c(w.from_rad),
            drift_speed_a: c(w.drift_speed_a),
            drift_speed_b: c(w.drift_speed_b),
            drift_speed_sigma: c(w.drift_speed_sigma),
            drift_dir_a: c(w.drift_dir_a),
            drift_dir_b: c(w.drift_dir_b),
            drift_dir_sigma: c(w.drift_dir_sigma),
            turb_u_a: c(w.turb_u_a),
            turb_u_b: c(w.turb_u_b),
            turb_u_sigma: c(w.turb_u_sigma),
            phi: w.turb_v_phi.map(c),
            chol: w.turb_v_chol.map(c),
            turb_v_gain: c(w.turb_v_gain),
            phi_w: w.turb_w_phi.map(c),
            chol_w: w.turb_w_chol.map(c),
            turb_w_gain: c(w.turb_w_gain),
            gust_p: c(w.gust_p),
            gust_amplitude: c(w.gust_amplitude_mps),
            gust_duration: c(w.gust_duration_s),
            dt: c(dt),
            record_start: w.record.map_or(NO_RECORD, |r| r.index),
            record_offset: c(w.record.map_or(0.0, |r| r.offset_s)),
        }
    }
}

lanes! {
/// State of the wind processes at one step boundary.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindState<T: Num> {
    /// Speed drift, m/s.
    pub drift_speed: T,
    /// Direction drift, rad.
    pub drift_dir: T,
    /// Longitudinal turbulence, m/s.
    pub turb_u: T,
    /// Lateral filter states (scaled).
    pub x1: T,
    pub x2: T,
    /// Time since the current gust started, s; negative when none is active.
    pub gust_t: T,
    /// Peak amplitude of the current gust, m/s.
    pub gust_amp: T,
    /// Vertical filter states (scaled; zero with the vertical balance off).
    pub z1: T,
    pub z2: T,
}
}

/// The stationary initial state of trajectory `id` (with the vertical
/// turbulence's when `vertical`).
pub fn wind_init<R: Real>(
    p: &WindParams<R>,
    key: [u32; 2],
    id: u32,
    vertical: bool,
) -> WindState<R> {
    let a = philox::draw(key, id, stream::INIT, 0);
    let b = philox::draw(key, id, stream::INIT, 1);
    let (n0, n1) = philox::normal_pair::<R>(a[0], a[1]);
    let (n2, n3) = philox::normal_pair::<R>(a[2], a[3]);
    let (n4, _) = philox::normal_pair::<R>(b[0], b[1]);
    let unit = if p.turb_u_sigma > R::zero() {
        R::one()
    } else {
        R::zero()
    };
    let (z1, z2) = if vertical {
        let c = philox::draw(key, id, stream::INIT, 2);
        let (m0, m1) = philox::normal_pair::<R>(c[0], c[1]);
        (unit * m0, unit * m1)
    } else {
        (R::zero(), R::zero())
    };
    WindState {
        drift_speed: p.drift_speed_sigma * n0,
        drift_dir: p.drift_dir_sigma * n1,
        turb_u: p.turb_u_sigma * n2,
        x1: unit * n3,
        x2: unit * n4,
        gust_t: -R::one(),
        gust_amp: R::zero(),
        z1,
        z2,
    }
}

/// Advances the wind from step `k - 1` to step `k` (k >= 1) of trajectory
/// `id` (each lane its own trajectory at its own step); the vertical
/// turbulence when `vertical`, from its own stream.
#[inline(always)]
pub fn wind_step<T: Num>(
    p: &WindParams<T>,
    s: &WindState<T>,
    key: [u32; 2],
    id: T::Each<u32>,
    k: T::Each<u32>,
    vertical: bool,
) -> WindState<T> {
    let a = T::draw(key, id, stream::STEP_A, k);
    let b = T::draw(key, id, stream::STEP_B, k);
    let (n0, n1) = T::normal_pair(a[0], a[1]);
    let (n2, n3) = T::normal_pair(a[2], a[3]);
    let (n4, _) = T::normal_pair(b[0], b[1]);
    let x1 = p.phi[0] * s.x1 + p.phi[1] * s.x2 + p.chol[0] * n3;
    let x2 = p.phi[2] * s.x1 + p.phi[3] * s.x2 + p.chol[1] * n3 + p.chol[2] * n4;
    // A gust ends once it has run its duration, to within half a step, so
    // that it blocks the next for exactly round(D / dt) steps whatever the
    // rounding of the running time (`climate::gust_start_probability`).
    let zero = T::zero();
    let running = s.gust_t.ge(zero);
    let advanced = s.gust_t + p.dt;
    let over = advanced.gt(p.gust_duration - T::c(0.5) * p.dt);
    let mut gust_t = T::select(running, T::select(over, -T::one(), advanced), s.gust_t);
    let starts = gust_t.lt(zero) & T::uniform01(b[2]).lt(p.gust_p);
    gust_t = T::select(starts, zero, gust_t);
    let gust_amp = T::select(
        starts,
        p.gust_amplitude * (T::c(0.5) + T::uniform01(b[3])),
        s.gust_amp,
    );
    let (z1, z2) = if vertical {
        let c = T::draw(key, id, stream::STEP_W, k);
        let (m0, m1) = T::normal_pair(c[0], c[1]);
        let w = &p.phi_w;
        let l = &p.chol_w;
        (
            w[0] * s.z1 + w[1] * s.z2 + l[0] * m0,
            w[2] * s.z1 + w[3] * s.z2 + l[1] * m0 + l[2] * m1,
        )
    } else {
        (s.z1, s.z2)
    };
    WindState {
        drift_speed: p.drift_speed_a * s.drift_speed + p.drift_speed_b * n0,
        drift_dir: p.drift_dir_a * s.drift_dir + p.drift_dir_b * n1,
        turb_u: p.turb_u_a * s.turb_u + p.turb_u_b * n2,
        x1,
        x2,
        gust_t,
        gust_amp,
        z1,
        z2,
    }
}

/// Vertical turbulence, m/s (up).
#[inline(always)]
pub fn turb_w<T: Num>(p: &WindParams<T>, s: &WindState<T>) -> T {
    p.turb_w_gain * (s.z1 + T::c(3f64.sqrt()) * s.z2)
}

/// Lateral turbulence, m/s.
#[inline(always)]
pub fn turb_v<T: Num>(p: &WindParams<T>, s: &WindState<T>) -> T {
    p.turb_v_gain * (s.x1 + T::c(3f64.sqrt()) * s.x2)
}

/// Current gust speed along the mean wind, m/s (zero between gusts).
#[inline(always)]
pub fn gust<T: Num>(p: &WindParams<T>, s: &WindState<T>) -> T {
    let phase = T::c(2.0 * std::f64::consts::PI) * s.gust_t / p.gust_duration;
    let on = T::c(0.5) * s.gust_amp * (T::one() - phase.sin_cos().1);
    T::select(s.gust_t.lt(T::zero()), T::zero(), on)
}

/// One point of a measured record as the engines read it: its time, s from
/// the record start, split into a leading and a trailing part (`hi + lo`,
/// so that differences keep their precision in f32 a year into a record),
/// and the mean wind at the flight altitude, where it blows towards
/// (x east, y north), m/s.
pub type RecordPoint<R> = [R; 4];

/// The points of a measured climate's record in the working precision.
pub fn record_points<R: Real>(m: &crate::model::wind::measured::Measured) -> Vec<RecordPoint<R>> {
    (0..m.record.samples.len())
        .map(|i| {
            let t = m.record.samples[i].t_s;
            let hi = R::c(t);
            let lo = R::c(t - hi.f64());
            let v = m.record.vector(i);
            [hi, lo, R::c(v[0] * m.factor), R::c(v[1] * m.factor)]
        })
        .collect()
}

/// Time of record point `j` after point `i`, s.
#[inline(always)]
fn record_since<R: Real>(rec: &[RecordPoint<R>], i: usize, j: usize) -> R {
    (rec[j][0] - rec[i][0]) + (rec[j][1] - rec[i][1])
}

/// The mean wind at step boundary `k`: (speed, from-direction in rad).
/// A parametric climate's is the trajectory's; a measured one's is the
/// record's, linear in the wind vector between points, `j` (the point at
/// or before the time, carried along the trajectory) advanced as time
/// passes. A calm gives the trajectory's mean direction to the turbulence.
/// Of lanes, lane `lane`'s (each lane's record time its own).
#[inline]
pub fn mean_wind<T: Num>(
    p: &WindParams<T>,
    lane: usize,
    rec: &[RecordPoint<T::R>],
    j: &mut u32,
    k: u32,
) -> (T::R, T::R) {
    let start = T::get(&p.record_start, lane);
    let (mean_speed, from_rad) = (p.mean_speed.lane(lane), p.from_rad.lane(lane));
    if start == NO_RECORD {
        return (mean_speed, from_rad);
    }
    record_wind(
        start,
        p.record_offset.lane(lane),
        p.dt.lane(lane),
        from_rad,
        rec,
        j,
        k,
    )
}

/// `mean_wind` in a measured record, from point `start` on, `offset` s after
/// it, in steps of `dt` s (`from_rad` in a calm).
#[inline]
fn record_wind<R: Real>(
    start: u32,
    offset: R,
    dt: R,
    from_rad: R,
    rec: &[RecordPoint<R>],
    j: &mut u32,
    k: u32,
) -> (R, R) {
    let i0 = start as usize;
    let t = offset + R::c(k as f64) * dt;
    let mut i = (*j).max(start) as usize;
    while i + 2 < rec.len() && record_since(rec, i0, i + 1) <= t {
        i += 1;
    }
    *j = i as u32;
    let (a, b) = (rec[i], rec[i + 1]);
    let t_a = record_since(rec, i0, i);
    let span = record_since(rec, i0, i + 1) - t_a;
    let f = ((t - t_a) / span).max(R::zero()).min(R::one());
    let vx = a[2] + (b[2] - a[2]) * f;
    let vy = a[3] + (b[3] - a[3]) * f;
    let speed = (vx * vx + vy * vy).sqrt();
    if speed < R::c(1e-3) {
        return (speed, from_rad);
    }
    (speed, fast_atan2(-vx, -vy))
}

/// The wind vector (x east, y north, m/s) of state `s` about the mean wind
/// `mean` = (speed, from-direction) of `mean_wind`.
#[inline(always)]
pub fn wind_vector<T: Num>(p: &WindParams<T>, s: &WindState<T>, mean: (T, T)) -> V2<T> {
    let along = (mean.0 + s.drift_speed).max(T::zero()) + s.turb_u + gust(p, s);
    let lateral = turb_v(p, s);
    // Meteorological from-direction phi (clockwise from north): the wind
    // blows towards (-sin phi, -cos phi).
    let (sf, cf) = (mean.1 + s.drift_dir).sin_cos();
    let to = V2::new(-sf, -cf);
    to.scale(along) + to.perp().scale(lateral)
}

/// Meteorological from-direction (deg clockwise from north, 0..360) of a wind vector.
pub fn from_deg(w: V2<f64>) -> f64 {
    (-w.x).atan2(-w.y).to_degrees().rem_euclid(360.0)
}
