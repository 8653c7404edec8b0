//! What a trajectory is at an instant and what it is commanded to do: the
//! state the equations of motion integrate and the controls held over a
//! control period. Their own file, so that the dynamics and the tether
//! (which both read a state) do not import each other.

use crate::model::num::lanes;
use crate::model::real::V2;

lanes! {
/// State of one aerostat (or of N in lanes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State<T: Num> {
    /// Position, m (x east, y north).
    pub pos: V2<T>,
    /// Hull heading alpha_a, rad counter-clockwise from east.
    pub heading: T,
    /// Ground velocity, m/s.
    pub vel: V2<T>,
    /// Yaw rate, rad/s.
    pub yaw_rate: T,
    /// Altitude of G above the anchor's ground, m, and its rate (up), m/s:
    /// integrated with the vertical balance on (`vertical::VerticalParams`),
    /// else held at the flight altitude and 0.
    pub z: T,
    pub vz: T,
}
}

lanes! {
/// Controls held over a control period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Controls<T: Num> {
    /// Sail angle relative to the hull gamma_s, rad.
    pub sail: T,
    /// Left engine thrust, N.
    pub f1: T,
    /// Right engine thrust, N.
    pub f2: T,
}
}
