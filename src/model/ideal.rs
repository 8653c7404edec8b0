//! The calm-air energy floor of a mission: what the physics asks of any
//! controller, computed from the documented equations without flying.
//!
//! In still air the aerostat must overcome the drag of its aligned hull
//! along every leg at the reference speed, through the engines' momentum
//! theory (normal working state: the inflow runs with the thrust), and must
//! supply the kinetic energy of every speed-up its turns need: from rest at
//! the start and after each stop, from the passing speed after each arc,
//! at the engines' efficiency and without induced losses. `skysail bench
//! --calm` flies the same mission in calm air and compares.

use crate::model::control::{plan_turns, Gains};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::flight::{fly, Context, FlightResult};
use crate::model::wind::{Direction, Drift, MeanSpeed};
use crate::model::Plan;

/// The calm-air floor of a mission, J.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ideal {
    /// Drag power along every leg at the reference speed, times the time.
    pub drag_j: f64,
    /// Kinetic energy of the planned speed-ups over the engines' efficiency.
    pub kinetic_j: f64,
}

impl Ideal {
    pub fn total_j(&self) -> f64 {
        self.drag_j + self.kinetic_j
    }
}

/// The plan with the wind stilled and the parameter uncertainty removed: one
/// trajectory of the nominal aerostat in calm air.
pub fn calm(plan: &Plan) -> Plan {
    let mut p = plan.clone();
    p.climate.speed = MeanSpeed::Fixed(0.0);
    p.climate.direction = Direction::Fixed { from_rad: 0.0 };
    p.climate.drift = Drift {
        speed_sigma_mps: 0.0,
        direction_sigma_rad: 0.0,
        ..p.climate.drift
    };
    p.climate.turbulence = None;
    p.climate.gusts = None;
    p.uncertainty.mass_sigma = 0.0;
    p.uncertainty.drag_sigma = 0.0;
    p.trajectories = 1;
    p
}

/// The calm-air floor of `plan`'s mission with the turns its controller plans.
pub fn ideal(plan: &Plan) -> Ideal {
    let g: &Gains = &plan.gains;
    let v = g.speed_mps;
    let e = &plan.design.engines;
    let engines = EngineParams::<f64>::new(e, plan.rho_kg_m3, plan.mission.control_period_s);
    let table = plan.table.lookup_at_density(plan.rho_kg_m3);
    let drag = table.table_lookup(0.0, 0.0, v)[0];
    let cruise_w = 2.0 * engine_power(&engines, 0.5 * drag, v);
    let drag_j = cruise_w * plan.path.length_m() / v;
    let m = plan.mass.mass_kg + plan.mass.added_axial_kg;
    let speed_ups: f64 = std::iter::once(0.0)
        .chain(plan_turns(plan, &plan.path).iter().map(|t| t.turn.speed))
        .map(|pass| 0.5 * m * (v * v - pass.min(v).powi(2)))
        .sum();
    Ideal {
        drag_j,
        kinetic_j: speed_ups / e.efficiency,
    }
}

/// The calm-air flight of `plan`'s mission (f64, nominal aerostat) and its floor.
pub fn calm_check(plan: &Plan) -> (FlightResult, Ideal) {
    let still = calm(plan);
    let ctx = Context::<f64>::new(&still);
    (fly(&ctx, 0, None, 1), ideal(&still))
}
