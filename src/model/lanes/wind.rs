//! Lane versions of the per-step wind generator: twins of
//! `generator::{wind_step, wind_vector, gust, turb_v}`, operation for
//! operation; Philox and the Box-Muller pairs are the lane bodies the scalar
//! generator calls with one lane.

use super::{L, M, V2};
use crate::model::real::Real;
use crate::model::wind::generator::{self as scalar, WindParams as ScalarParams};
use crate::model::wind::philox::{self, stream};

/// `generator::WindParams` of N trajectories (the record's fields stay
/// with each trajectory: `mean_wind` is per lane).
#[derive(Clone, Copy, Debug)]
pub struct WindParams<R, const N: usize> {
    pub drift_speed_a: L<R, N>,
    pub drift_speed_b: L<R, N>,
    pub drift_dir_a: L<R, N>,
    pub drift_dir_b: L<R, N>,
    pub turb_u_a: L<R, N>,
    pub turb_u_b: L<R, N>,
    pub phi: [L<R, N>; 4],
    pub chol: [L<R, N>; 3],
    pub turb_v_gain: L<R, N>,
    pub gust_p: L<R, N>,
    pub gust_amplitude: L<R, N>,
    pub gust_duration: L<R, N>,
    pub dt: L<R, N>,
}

impl<R: Real, const N: usize> WindParams<R, N> {
    pub fn from_fn(mut f: impl FnMut(usize) -> ScalarParams<R>) -> Self {
        let p: [ScalarParams<R>; N] = std::array::from_fn(&mut f);
        Self {
            drift_speed_a: L::from_fn(|i| p[i].drift_speed_a),
            drift_speed_b: L::from_fn(|i| p[i].drift_speed_b),
            drift_dir_a: L::from_fn(|i| p[i].drift_dir_a),
            drift_dir_b: L::from_fn(|i| p[i].drift_dir_b),
            turb_u_a: L::from_fn(|i| p[i].turb_u_a),
            turb_u_b: L::from_fn(|i| p[i].turb_u_b),
            phi: std::array::from_fn(|j| L::from_fn(|i| p[i].phi[j])),
            chol: std::array::from_fn(|j| L::from_fn(|i| p[i].chol[j])),
            turb_v_gain: L::from_fn(|i| p[i].turb_v_gain),
            gust_p: L::from_fn(|i| p[i].gust_p),
            gust_amplitude: L::from_fn(|i| p[i].gust_amplitude),
            gust_duration: L::from_fn(|i| p[i].gust_duration),
            dt: L::from_fn(|i| p[i].dt),
        }
    }
}

/// `generator::WindState` of N trajectories.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindState<R, const N: usize> {
    pub drift_speed: L<R, N>,
    pub drift_dir: L<R, N>,
    pub turb_u: L<R, N>,
    pub x1: L<R, N>,
    pub x2: L<R, N>,
    pub gust_t: L<R, N>,
    pub gust_amp: L<R, N>,
}

impl<R: Real, const N: usize> WindState<R, N> {
    pub fn from_fn(mut f: impl FnMut(usize) -> scalar::WindState<R>) -> Self {
        let s: [scalar::WindState<R>; N] = std::array::from_fn(&mut f);
        Self {
            drift_speed: L::from_fn(|i| s[i].drift_speed),
            drift_dir: L::from_fn(|i| s[i].drift_dir),
            turb_u: L::from_fn(|i| s[i].turb_u),
            x1: L::from_fn(|i| s[i].x1),
            x2: L::from_fn(|i| s[i].x2),
            gust_t: L::from_fn(|i| s[i].gust_t),
            gust_amp: L::from_fn(|i| s[i].gust_amp),
        }
    }
    /// Lane `i` becomes the scalar state `s`.
    pub fn set_lane(&mut self, i: usize, s: &scalar::WindState<R>) {
        self.drift_speed.0[i] = s.drift_speed;
        self.drift_dir.0[i] = s.drift_dir;
        self.turb_u.0[i] = s.turb_u;
        self.x1.0[i] = s.x1;
        self.x2.0[i] = s.x2;
        self.gust_t.0[i] = s.gust_t;
        self.gust_amp.0[i] = s.gust_amp;
    }
    /// Lane `i` as a scalar state.
    pub fn lane(&self, i: usize) -> scalar::WindState<R> {
        scalar::WindState {
            drift_speed: self.drift_speed.0[i],
            drift_dir: self.drift_dir.0[i],
            turb_u: self.turb_u.0[i],
            x1: self.x1.0[i],
            x2: self.x2.0[i],
            gust_t: self.gust_t.0[i],
            gust_amp: self.gust_amp.0[i],
        }
    }
}

/// Twin of `philox::normal_pair` (its lane body).
#[inline(always)]
fn normal_pair<R: Real, const N: usize>(a: [u32; N], b: [u32; N]) -> (L<R, N>, L<R, N>) {
    let (x, y) = philox::normal_pair_lanes::<R, N>(a, b);
    (L(x), L(y))
}

/// Twin of `philox::draw`: the four words of each lane's draw.
#[inline(always)]
fn draw<const N: usize>(key: [u32; 2], id: [u32; N], stream: u32, k: [u32; N]) -> [[u32; N]; 4] {
    philox::philox4x32_10_lanes([id, [stream; N], k, [0; N]], key)
}

/// Twin of `generator::wind_step`: lane `i` is trajectory `id[i]` advancing
/// to its step `k[i]`.
#[inline(always)]
pub fn wind_step<R: Real, const N: usize>(
    p: &WindParams<R, N>,
    s: &WindState<R, N>,
    key: [u32; 2],
    id: [u32; N],
    k: [u32; N],
) -> WindState<R, N> {
    let a = draw(key, id, stream::STEP_A, k);
    let b = draw(key, id, stream::STEP_B, k);
    let (n0, n1) = normal_pair::<R, N>(a[0], a[1]);
    let (n2, n3) = normal_pair::<R, N>(a[2], a[3]);
    let (n4, _) = normal_pair::<R, N>(b[0], b[1]);
    let x1 = p.phi[0] * s.x1 + p.phi[1] * s.x2 + p.chol[0] * n3;
    let x2 = p.phi[2] * s.x1 + p.phi[3] * s.x2 + p.chol[1] * n3 + p.chol[2] * n4;
    let zero = L::zero();
    let running = s.gust_t.ge(zero);
    let advanced = s.gust_t + p.dt;
    let over = advanced.gt(p.gust_duration - L::c(0.5) * p.dt);
    let mut gust_t = L::select(running, L::select(over, -L::one(), advanced), s.gust_t);
    let u2 = L::from_fn(|i| R::c(philox::uniform01(b[2][i])));
    let u3 = L::from_fn(|i| R::c(philox::uniform01(b[3][i])));
    let starts: M<N> = gust_t.lt(zero) & u2.lt(p.gust_p);
    gust_t = L::select(starts, zero, gust_t);
    let gust_amp = L::select(starts, p.gust_amplitude * (L::c(0.5) + u3), s.gust_amp);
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

/// Twin of `generator::turb_v`.
#[inline(always)]
pub fn turb_v<R: Real, const N: usize>(p: &WindParams<R, N>, s: &WindState<R, N>) -> L<R, N> {
    p.turb_v_gain * (s.x1 + L::c(3f64.sqrt()) * s.x2)
}

/// Twin of `generator::gust`.
#[inline(always)]
pub fn gust<R: Real, const N: usize>(p: &WindParams<R, N>, s: &WindState<R, N>) -> L<R, N> {
    let phase = L::c(2.0 * std::f64::consts::PI) * s.gust_t / p.gust_duration;
    let on = L::c(0.5) * s.gust_amp * (L::one() - phase.sin_cos().1);
    L::select(s.gust_t.lt(L::zero()), L::zero(), on)
}

/// Twin of `generator::wind_vector`, with each lane's mean wind (speed,
/// from-direction) from `generator::mean_wind`.
#[inline(always)]
pub fn wind_vector<R: Real, const N: usize>(
    p: &WindParams<R, N>,
    s: &WindState<R, N>,
    mean: (L<R, N>, L<R, N>),
) -> V2<R, N> {
    let along = (mean.0 + s.drift_speed).max(L::zero()) + s.turb_u + gust(p, s);
    let lateral = turb_v(p, s);
    let dir = mean.1 + s.drift_dir;
    let (sf, cf) = dir.sin_cos();
    let to = V2::new(-sf, -cf);
    to.scale(along) + to.perp().scale(lateral)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::flight::TrajectoryConsts;
    use crate::scenario::{self, Overrides};

    /// Steps (of all lanes) flown inside a gust.
    fn check<R: Real, const N: usize>(toml: &str) -> usize {
        let run = scenario::from_str(
            toml,
            "t.toml",
            std::path::Path::new("."),
            &Overrides::default(),
        )
        .unwrap();
        let plan = &run.plan;
        let key = plan.key();
        let tc: [TrajectoryConsts<R>; N] =
            std::array::from_fn(|i| TrajectoryConsts::new(plan, 3 * i as u32 + 1));
        let id: [u32; N] = std::array::from_fn(|i| 3 * i as u32 + 1);
        let p = WindParams::from_fn(|i| tc[i].wind);
        let mut s: [scalar::WindState<R>; N] =
            std::array::from_fn(|i| scalar::wind_init(&tc[i].wind, key, id[i]));
        // Lanes at different steps, run long enough for gusts to start and
        // end.
        let mut k: [u32; N] = std::array::from_fn(|i| 1 + 37 * i as u32);
        let mut gusty = 0;
        for _ in 0..4000 {
            let ls = wind_step(&p, &WindState::from_fn(|i| s[i]), key, id, k);
            let mean = (
                L::from_fn(|i| tc[i].wind.mean_speed),
                L::from_fn(|i| tc[i].wind.from_rad),
            );
            let w = wind_vector(&p, &ls, mean);
            for i in 0..N {
                let want = scalar::wind_step(&tc[i].wind, &s[i], key, id[i], k[i]);
                let got = ls.lane(i);
                assert_eq!(
                    format!("{got:?}"),
                    format!("{want:?}"),
                    "lane {i} step {}",
                    k[i]
                );
                let wv = scalar::wind_vector(
                    &tc[i].wind,
                    &want,
                    (tc[i].wind.mean_speed, tc[i].wind.from_rad),
                );
                assert_eq!(
                    (w.x.0[i].f64().to_bits(), w.y.0[i].f64().to_bits()),
                    (wv.x.f64().to_bits(), wv.y.f64().to_bits())
                );
                gusty += usize::from(want.gust_t >= R::zero());
                s[i] = want;
                k[i] += 1;
            }
        }
        gusty
    }

    #[test]
    fn the_lane_wind_equals_the_scalar_wind_bit_for_bit() {
        // The forest transect's climate has gusts.
        let forest = include_str!("../../../scenarios/forest-transect.toml");
        let crop = include_str!("../../../scenarios/crop-survey.toml");
        assert!(check::<f32, 8>(forest) > 0 && check::<f64, 4>(forest) > 0);
        check::<f32, 8>(crop);
        check::<f64, 4>(crop);
    }
}
