//! The per-step wind generator: drift, Dryden turbulence and gusts.
//!
//! The wind is sampled at step boundaries t_k = k dt (the integrator
//! interpolates linearly inside a step). Step k draws its random numbers from
//! Philox counters (trajectory, stream, k, 0), so the history is a pure
//! function of the seed and the trajectory index. `wind_init`, `wind_step`
//! and `wind_vector` are the twins of the WGSL functions of the same names.

use super::climate::TrajectoryWind;
use super::philox::{self, stream};
use crate::model::real::{Real, V2};

/// Per-trajectory wind constants in the working precision.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindParams<R> {
    pub mean_speed: R,
    /// Unit vector the mean wind blows towards (global frame).
    pub from_rad: R,
    pub drift_speed_a: R,
    pub drift_speed_b: R,
    pub drift_speed_sigma: R,
    pub drift_dir_a: R,
    pub drift_dir_b: R,
    pub drift_dir_sigma: R,
    pub turb_u_a: R,
    pub turb_u_b: R,
    pub turb_u_sigma: R,
    pub phi: [R; 4],
    pub chol: [R; 3],
    pub turb_v_gain: R,
    pub gust_p: R,
    pub gust_amplitude: R,
    pub gust_duration: R,
    pub dt: R,
    /// Measured climate: the record point at or before the start
    /// (`NO_RECORD` for a parametric climate) and the start's offset from
    /// it, s.
    pub record_start: u32,
    pub record_offset: R,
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
            gust_p: c(w.gust_p),
            gust_amplitude: c(w.gust_amplitude_mps),
            gust_duration: c(w.gust_duration_s),
            dt: c(dt),
            record_start: w.record.map_or(NO_RECORD, |r| r.index),
            record_offset: c(w.record.map_or(0.0, |r| r.offset_s)),
        }
    }
}

/// State of the wind processes at one step boundary.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindState<R> {
    /// Speed drift, m/s.
    pub drift_speed: R,
    /// Direction drift, rad.
    pub drift_dir: R,
    /// Longitudinal turbulence, m/s.
    pub turb_u: R,
    /// Lateral filter states (scaled).
    pub x1: R,
    pub x2: R,
    /// Time since the current gust started, s; negative when none is active.
    pub gust_t: R,
    /// Peak amplitude of the current gust, m/s.
    pub gust_amp: R,
}

/// The stationary initial state of trajectory `id`.
pub fn wind_init<R: Real>(p: &WindParams<R>, key: [u32; 2], id: u32) -> WindState<R> {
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
    WindState {
        drift_speed: p.drift_speed_sigma * n0,
        drift_dir: p.drift_dir_sigma * n1,
        turb_u: p.turb_u_sigma * n2,
        x1: unit * n3,
        x2: unit * n4,
        gust_t: -R::one(),
        gust_amp: R::zero(),
    }
}

/// Advances the wind from step `k - 1` to step `k` (k >= 1).
#[inline]
pub fn wind_step<R: Real>(
    p: &WindParams<R>,
    s: &WindState<R>,
    key: [u32; 2],
    id: u32,
    k: u32,
) -> WindState<R> {
    let a = philox::draw(key, id, stream::STEP_A, k);
    let b = philox::draw(key, id, stream::STEP_B, k);
    let (n0, n1) = philox::normal_pair::<R>(a[0], a[1]);
    let (n2, n3) = philox::normal_pair::<R>(a[2], a[3]);
    let (n4, _) = philox::normal_pair::<R>(b[0], b[1]);
    let x1 = p.phi[0] * s.x1 + p.phi[1] * s.x2 + p.chol[0] * n3;
    let x2 = p.phi[2] * s.x1 + p.phi[3] * s.x2 + p.chol[1] * n3 + p.chol[2] * n4;
    let mut gust_t = s.gust_t;
    let mut gust_amp = s.gust_amp;
    // A gust ends once it has run its duration, to within half a step, so
    // that it blocks the next for exactly round(D / dt) steps whatever the
    // rounding of the running time (`climate::gust_start_probability`).
    if gust_t >= R::zero() {
        gust_t = gust_t + p.dt;
        if gust_t > p.gust_duration - R::c(0.5) * p.dt {
            gust_t = -R::one();
        }
    }
    if gust_t < R::zero() && R::c(philox::uniform01(b[2])) < p.gust_p {
        gust_t = R::zero();
        gust_amp = p.gust_amplitude * (R::c(0.5) + R::c(philox::uniform01(b[3])));
    }
    WindState {
        drift_speed: p.drift_speed_a * s.drift_speed + p.drift_speed_b * n0,
        drift_dir: p.drift_dir_a * s.drift_dir + p.drift_dir_b * n1,
        turb_u: p.turb_u_a * s.turb_u + p.turb_u_b * n2,
        x1,
        x2,
        gust_t,
        gust_amp,
    }
}

/// Lateral turbulence, m/s.
#[inline(always)]
pub fn turb_v<R: Real>(p: &WindParams<R>, s: &WindState<R>) -> R {
    p.turb_v_gain * (s.x1 + R::c(3f64.sqrt()) * s.x2)
}

/// Current gust speed along the mean wind, m/s.
#[inline(always)]
pub fn gust<R: Real>(p: &WindParams<R>, s: &WindState<R>) -> R {
    if s.gust_t < R::zero() {
        return R::zero();
    }
    let phase = R::c(2.0 * std::f64::consts::PI) * s.gust_t / p.gust_duration;
    R::c(0.5) * s.gust_amp * (R::one() - phase.sin_cos_fast().1)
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
#[inline]
pub fn mean_wind<R: Real>(
    p: &WindParams<R>,
    rec: &[RecordPoint<R>],
    j: &mut u32,
    k: u32,
) -> (R, R) {
    if p.record_start == NO_RECORD {
        return (p.mean_speed, p.from_rad);
    }
    let i0 = p.record_start as usize;
    let t = p.record_offset + R::c(k as f64) * p.dt;
    let mut i = (*j).max(p.record_start) as usize;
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
        return (speed, p.from_rad);
    }
    (speed, (-vx).atan2(-vy))
}

/// The wind vector (x east, y north, m/s) of state `s` about the mean wind
/// `mean` = (speed, from-direction) of `mean_wind`.
#[inline]
pub fn wind_vector<R: Real>(p: &WindParams<R>, s: &WindState<R>, mean: (R, R)) -> V2<R> {
    let along = (mean.0 + s.drift_speed).max(R::zero()) + s.turb_u + gust(p, s);
    let lateral = turb_v(p, s);
    // Meteorological from-direction phi (clockwise from north): the wind
    // blows towards (-sin phi, -cos phi).
    let (sf, cf) = (mean.1 + s.drift_dir).sin_cos_fast();
    let to = V2::new(-sf, -cf);
    to.scale(along) + to.perp().scale(lateral)
}

/// Meteorological from-direction (deg clockwise from north, 0..360) of a wind vector.
pub fn from_deg(w: V2<f64>) -> f64 {
    (-w.x).atan2(-w.y).to_degrees().rem_euclid(360.0)
}
