//! What a trajectory is at an instant and what it is commanded to do: the
//! state the equations of motion integrate and the controls held over a
//! control period. Their own file, so that the dynamics and the tether
//! (which both read a state) do not import each other.

use crate::model::real::V2;

/// State of one aerostat.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State<R> {
    /// Position, m (x east, y north).
    pub pos: V2<R>,
    /// Hull heading alpha_a, rad counter-clockwise from east.
    pub heading: R,
    /// Ground velocity, m/s.
    pub vel: V2<R>,
    /// Yaw rate, rad/s.
    pub yaw_rate: R,
}

/// Controls held over a control period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Controls<R> {
    /// Sail angle relative to the hull gamma_s, rad.
    pub sail: R,
    /// Left engine thrust, N.
    pub f1: R,
    /// Right engine thrust, N.
    pub f2: R,
}
