//! Lane versions of the winch: twins of
//! `tether::{winch_command, winch_reel, winch_power}`, operation for
//! operation (the line's load, `tether_force`, is with the equations of
//! motion in `dynamics.rs`).

use super::dynamics::{State, TetherLoad, TetherStep};
use super::path::Tracking;
use super::{L, M, V2};
use crate::model::real::Real;
use crate::model::tether::{
    tension_ceiling, TetherParams, WINCH_PRETENSION_N, WINCH_PULL_MPS, WINCH_RADIUS_GAIN_PER_S,
    WINCH_TENSION_GAIN_PER_S,
};

/// Twin of `tether::winch_power`.
#[inline(always)]
pub fn winch_power<R: Real, const N: usize>(
    tp: &TetherParams<R>,
    t: L<R, N>,
    reel: L<R, N>,
) -> L<R, N> {
    let eff = L::splat(tp.efficiency);
    L::select(
        reel.lt(L::zero()),
        -t * reel / eff,
        -t * reel * eff * L::splat(tp.regen),
    )
}

/// Twin of `tether::winch_command`.
#[inline(always)]
pub fn winch_command<R: Real, const N: usize>(
    tp: &TetherParams<R>,
    ts: &TetherStep<R, N>,
    s: &State<R, N>,
    track: &Tracking<R, N>,
    line: &TetherLoad<R, N>,
    abandoned: M<N>,
) -> L<R, N> {
    let zero = L::zero();
    if !tp.on {
        return zero;
    }
    let one = L::one();
    let ea = L::splat(tp.ea);
    let h = L::splat(tp.height);
    let nearest = s.pos - track.tangent.perp().scale(track.cross_track);
    let r = nearest + V2::from_angle(s.heading).scale(L::splat(tp.arm)) - ts.anchor;
    let path_len = (r.dot(r) + h * h).sqrt();
    let path_rate = track.tangent.scale(track.speed).dot(r) / path_len;
    let stretch = one + line.tension / ea;
    let to_path = path_len / stretch;
    let radius = path_rate / stretch
        + (L::c(WINCH_RADIUS_GAIN_PER_S) * (to_path - ts.l0)).max(-L::c(WINCH_PULL_MPS));
    let floor = line.length / (one + L::c(WINCH_PRETENSION_N) / ea);
    let ceiling_t = L::from_fn(|i| tension_ceiling(tp, line.length.0[i]));
    let ceiling = line.length / (one + ceiling_t / ea);
    let k = L::c(WINCH_TENSION_GAIN_PER_S);
    let fastest_out = line.length_rate + k * (floor - ts.l0);
    let fastest_in = line.length_rate + k * (ceiling - ts.l0);
    let reel_max = L::splat(tp.reel_max);
    let cmd = radius
        .min(fastest_out)
        .max(fastest_in)
        .max(-reel_max)
        .min(reel_max);
    L::select(abandoned, zero, cmd)
}

/// Twin of `tether::winch_reel`.
#[inline(always)]
pub fn winch_reel<R: Real, const N: usize>(
    tp: &TetherParams<R>,
    reel: L<R, N>,
    cmd: L<R, N>,
    l0: L<R, N>,
    dt: L<R, N>,
) -> L<R, N> {
    let step = L::splat(tp.reel_step);
    let r = reel + (cmd - reel).max(-step).min(step);
    r.max((L::splat(tp.l_min) - l0) / dt)
        .min((L::splat(tp.l_max) - l0) / dt)
}
