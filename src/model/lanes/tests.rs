//! The stages at the lane type against the same stages at the scalar type,
//! bit for bit: what holds the lane engine to the scalar reference is that
//! every operation of [`L`] is the scalar operation lane by lane, and that
//! [`Lanes`] moves every field of a structure between the two.

use super::*;
use crate::model::design::Design;
use crate::model::dynamics::{rk4_step, Body, Controls, State};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::flight::{Context, Flight, TrajectoryConsts};
use crate::model::real::{Kahan, V2 as V};
use crate::model::tether::{tether_force, TetherStep, TENSION_BINS};
use crate::model::wind::generator::{wind_init, wind_step, wind_vector, WindState};
use crate::scenario::{self, Overrides};
use proptest::prelude::*;

/// A small deterministic spread of values in [lo, hi].
fn spread(i: usize, salt: u32, lo: f64, hi: f64) -> f64 {
    let x = crate::model::wind::philox::draw([7, 11], i as u32, salt, 3)[0];
    lo + (hi - lo) * (x as f64 / u32::MAX as f64)
}

fn plan_of(toml: &str) -> scenario::Run {
    scenario::from_str(
        toml,
        "t.toml",
        std::path::Path::new("."),
        &Overrides::default(),
    )
    .unwrap()
}

fn rk4_lanes_against_scalar<R: Real, const N: usize>(toml: &str) {
    let run = plan_of(toml);
    let plan = &run.plan;
    let ctx = Context::<R>::new(plan);
    let tp = &ctx.tether;
    let body: [Body<R>; N] =
        std::array::from_fn(|i| TrajectoryConsts::<R>::new(plan, i as u32).body);
    let s: [State<R>; N] = std::array::from_fn(|i| State {
        pos: V::new(
            R::c(spread(i, 1, 0.0, 250.0)),
            R::c(spread(i, 2, -40.0, 160.0)),
        ),
        heading: R::c(spread(i, 3, -3.2, 3.2)),
        vel: V::new(R::c(spread(i, 4, -3.0, 3.0)), R::c(spread(i, 5, -3.0, 3.0))),
        yaw_rate: R::c(spread(i, 6, -0.3, 0.3)),
        z: R::c(spread(i, 18, 60.0, 140.0)),
        vz: R::c(spread(i, 19, -0.5, 0.5)),
    });
    let c: [Controls<R>; N] = std::array::from_fn(|i| Controls {
        sail: R::c(spread(i, 7, -0.5, 0.5)),
        f1: R::c(spread(i, 8, -80.0, 80.0)),
        f2: R::c(spread(i, 9, -80.0, 80.0)),
    });
    // Lane 0 in a calm: the zero-airspeed branch.
    let wind = |i: usize, salt: u32| {
        if i == 0 {
            s[0].vel
        } else {
            V::new(
                R::c(spread(i, salt, -9.0, 9.0)),
                R::c(spread(i, salt + 1, -9.0, 9.0)),
            )
        }
    };
    let w0: [V<R>; N] = std::array::from_fn(|i| wind(i, 10));
    let w1: [V<R>; N] = std::array::from_fn(|i| if i == 0 { w0[0] } else { wind(i, 12) });
    let dt: [R; N] = std::array::from_fn(|i| R::c(if i % 3 == 0 { 0.05 } else { 0.025 }));
    let ts: [TetherStep<R>; N] = std::array::from_fn(|i| TetherStep {
        anchor: V::new(R::c(spread(i, 14, -10.0, 10.0)), R::c(60.0)),
        anchor_vel: V::new(R::zero(), R::c(spread(i, 15, 0.0, 0.5))),
        // Some lines taut, some slack.
        l0: R::c(spread(i, 16, 60.0, 240.0)),
        reel: R::c(spread(i, 17, -1.0, 1.0)),
        lift: R::c(spread(i, 20, 20.0, 150.0)),
        wz: R::c(spread(i, 21, -1.0, 1.0)),
        dwz: R::c(spread(i, 22, -0.5, 0.5)),
    });
    // A massless line goes slack; a heavy one always hangs in tension.
    if tp.on && tp.weight == R::zero() {
        let taut = (0..N)
            .filter(|&i| tether_force(tp, &ts[i], &s[i], w0[i], R::zero()).tension > R::zero())
            .count();
        assert!(taut > 0 && taut < N, "{taut} of {N} taut");
    }
    let (next, mask) = rk4_step(
        &ctx.table,
        &Body::<L<R, N>>::from_lanes(|i| body[i]),
        &State::<L<R, N>>::from_lanes(|i| s[i]),
        &Controls::<L<R, N>>::from_lanes(|i| c[i]),
        V::<L<R, N>>::from_lanes(|i| w0[i]),
        V::<L<R, N>>::from_lanes(|i| w1[i]),
        L(dt),
        tp,
        &ctx.vertical,
        &TetherStep::<L<R, N>>::from_lanes(|i| ts[i]),
    );
    for i in 0..N {
        let (want, want_mask) = rk4_step(
            &ctx.table,
            &body[i],
            &s[i],
            &c[i],
            w0[i],
            w1[i],
            dt[i],
            tp,
            &ctx.vertical,
            &ts[i],
        );
        let (got, got_mask) = (next.lane(i), mask.0[i]);
        assert_eq!(
            format!("{got:?} {:?}", got_mask.f64().to_bits()),
            format!("{want:?} {:?}", want_mask.f64().to_bits()),
            "lane {i}"
        );
    }
}

#[test]
fn the_rk4_step_in_lanes_equals_it_lane_by_lane_bit_for_bit() {
    let tethered = include_str!("../../../scenarios/tethered-sweep.toml");
    let massless = tethered.replace(
        "mass_per_length_kg_m = 0.0068",
        "mass_per_length_kg_m = 0.0",
    );
    let free = include_str!("../../../scenarios/crop-survey.toml");
    for toml in [tethered, &massless, free] {
        rk4_lanes_against_scalar::<f32, 8>(toml);
        rk4_lanes_against_scalar::<f64, 4>(toml);
        rk4_lanes_against_scalar::<f32, 16>(toml);
    }
}

/// Steps (of all lanes) flown inside a gust.
fn wind_lanes_against_scalar<R: Real, const N: usize>(toml: &str) -> usize {
    let run = plan_of(toml);
    let plan = &run.plan;
    let vertical = plan.vertical.is_some();
    let key = plan.key();
    let id: [u32; N] = std::array::from_fn(|i| 3 * i as u32 + 1);
    let tc: [TrajectoryConsts<R>; N] = std::array::from_fn(|i| TrajectoryConsts::new(plan, id[i]));
    let p = crate::model::wind::WindParams::<L<R, N>>::from_lanes(|i| tc[i].wind);
    let mut s: [WindState<R>; N] =
        std::array::from_fn(|i| wind_init(&tc[i].wind, key, id[i], vertical));
    // Lanes at different steps, run long enough for gusts to start and end.
    let mut k: [u32; N] = std::array::from_fn(|i| 1 + 37 * i as u32);
    let mut gusty = 0;
    for _ in 0..4000 {
        let ls = wind_step(
            &p,
            &WindState::<L<R, N>>::from_lanes(|i| s[i]),
            key,
            id,
            k,
            vertical,
        );
        let w = wind_vector(&p, &ls, (p.mean_speed, p.from_rad));
        for i in 0..N {
            let want = wind_step(&tc[i].wind, &s[i], key, id[i], k[i], vertical);
            assert_eq!(
                format!("{:?}", ls.lane(i)),
                format!("{want:?}"),
                "lane {i} step {}",
                k[i]
            );
            let wv = wind_vector(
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
fn the_wind_in_lanes_equals_it_lane_by_lane_bit_for_bit() {
    // The forest transect's climate has gusts.
    let forest = include_str!("../../../scenarios/forest-transect.toml");
    let crop = include_str!("../../../scenarios/crop-survey.toml");
    assert!(wind_lanes_against_scalar::<f32, 8>(forest) > 0);
    assert!(wind_lanes_against_scalar::<f64, 4>(forest) > 0);
    wind_lanes_against_scalar::<f32, 8>(crop);
    wind_lanes_against_scalar::<f64, 4>(crop);
    // The tethered sweep flies the vertical balance: its vertical turbulence.
    let tethered = include_str!("../../../scenarios/tethered-sweep.toml");
    wind_lanes_against_scalar::<f32, 8>(tethered);
}

#[test]
fn the_engine_power_in_lanes_equals_it_lane_by_lane_in_every_state() {
    let p = EngineParams::<f32>::new(&Design::reference().engines, 1.2, 0.1);
    // Thrusts both ways and airspeeds through the normal, vortex-ring and
    // windmill-brake states (and zero thrust).
    let thrusts = [-80.0, -30.0, -1.0, 0.0, 0.5, 12.0, 45.0, 80.0];
    for v in (-60..=60).map(|i| i as f32 * 0.25) {
        let got = engine_power(&p, L(thrusts), L::splat(v));
        for (i, &t) in thrusts.iter().enumerate() {
            let want = engine_power(&p, t, v);
            assert_eq!(got.0[i].to_bits(), want.to_bits(), "T {t} N, V {v} m/s");
        }
    }
}

/// A flight with every field drawn from `x` (and the lane's place), so that
/// no two fields and no two lanes hold the same value.
fn flight_of(x: &[u32], lane: usize) -> Flight<f32> {
    let d = std::cell::Cell::new(0usize);
    let n = || {
        d.set(d.get() + 1);
        let i = d.get();
        x[(i + 7 * lane) % x.len()].wrapping_add((i * 131 + lane) as u32)
    };
    let r = || f32::from_bits(n() & 0x7f7f_ffff) - 1e30 * (n() % 2) as f32;
    let v = || V::new(r(), r());
    let kahan = || Kahan {
        sum: r(),
        comp: r(),
    };
    let outcomes = [
        None,
        Some(crate::model::flight::Outcome::Completed),
        Some(crate::model::flight::Outcome::PulledDown),
    ];
    let mut hist = [0u32; TENSION_BINS];
    Flight {
        k: n(),
        s: State {
            pos: v(),
            heading: r(),
            vel: v(),
            yaw_rate: r(),
            z: r(),
            vz: r(),
        },
        ws: WindState {
            drift_speed: r(),
            drift_dir: r(),
            turb_u: r(),
            x1: r(),
            x2: r(),
            gust_t: r(),
            gust_amp: r(),
            z1: r(),
            z2: r(),
        },
        record_j: n(),
        w0: v(),
        c: Controls {
            sail: r(),
            f1: r(),
            f2: r(),
        },
        seg: n() as usize,
        saturated: n() % 2 == 1,
        saturated_steps: n(),
        window: [n(), n(), n(), n(), n()],
        stall_mark: r(),
        stall_steps: n(),
        abandoned: n() % 2 == 1,
        mseg: n() as usize,
        path_error: r(),
        p0: r(),
        wr0: r(),
        energy: kahan(),
        work: kahan(),
        e2: kahan(),
        distance: kahan(),
        in_corridor: n(),
        max_e: r(),
        progress: r(),
        covered: r(),
        fallback: n(),
        flown: n(),
        ended: outcomes[n() as usize % 3],
        l0: r(),
        reel: r(),
        reel_cmd: r(),
        max_tension: r(),
        max_anchor: r(),
        max_grounded: r(),
        tension: r(),
        min_margin: r(),
        slack_steps: n(),
        winch_energy: kahan(),
        tension_hist: {
            for h in hist.iter_mut() {
                *h = n();
            }
            hist
        },
        lift: r(),
        lift_cmd: r(),
        lift_ff: r(),
        hold_awake: n() % 2 == 1,
        wz0: r(),
        elevation: r(),
        alt_e2: kahan(),
        max_alt_e: r(),
        min_alt: r(),
        min_elev: r(),
        max_elev: r(),
        elev_hist: {
            let mut e = [0u32; crate::model::vertical::ELEVATION_BINS];
            for h in e.iter_mut() {
                *h = n();
            }
            e
        },
        min_lift: r(),
        max_lift: r(),
        buoyancy_energy: kahan(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// A lane written from a flight and read back gives every field of
    /// that flight, and the other lanes keep theirs.
    #[test]
    fn a_lane_written_from_a_flight_reads_back_every_field(
        x in proptest::collection::vec(any::<u32>(), 1..64),
        lane in 0usize..16,
    ) {
        let mut lanes = Flight::<L<f32, 16>>::from_lanes(|i| flight_of(&x, i + 16));
        let before: Vec<String> = (0..16).map(|i| format!("{:?}", lanes.lane(i))).collect();
        let f = flight_of(&x, lane);
        lanes.set_lane(lane, &f);
        for (i, was) in before.iter().enumerate() {
            let got = format!("{:?}", lanes.lane(i));
            if i == lane {
                prop_assert_eq!(got, format!("{f:?}"));
            } else {
                prop_assert_eq!(&got, was);
            }
        }
        let all = Flight::<L<f32, 16>>::splat(&f);
        for i in 0..16 {
            prop_assert_eq!(format!("{:?}", all.lane(i)), format!("{f:?}"));
        }
    }
}
