//! The aerostat as designed: hull, sails and engines in SI units.
//!
//! This is the validated, typed form of a scenario's `[aerostat]` block.
//! Everything below the scenario layer reads these fields; angles are in
//! radians here and in degrees only in files.

/// Hull, a prolate ellipsoid (paper section 3: 12 m x 3 m, semi-axes 6 m and 1.5 m).
#[derive(Clone, Debug, PartialEq)]
pub struct Hull {
    /// Semi-major axis (half the length), m.
    pub semi_length_m: f64,
    /// Semi-minor axis (half the maximum diameter), m.
    pub semi_diameter_m: f64,
    /// Centre of gravity G from the nose along the axis, m.
    pub cg_from_nose_m: f64,
}

impl Hull {
    /// Envelope volume, m^3.
    pub fn volume_m3(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.semi_length_m * self.semi_diameter_m.powi(2)
    }
    /// Projected side (planform) area, m^2.
    pub fn side_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.semi_length_m * self.semi_diameter_m
    }
    /// Fineness ratio a/b.
    pub fn fineness(&self) -> f64 {
        self.semi_length_m / self.semi_diameter_m
    }
    /// Distance from G aft to the centroid of side area (the hull centre), m.
    pub fn centroid_aft_of_cg_m(&self) -> f64 {
        self.semi_length_m - self.cg_from_nose_m
    }
}

/// The rigid vertical sails, all alike, pivoting together about the vertical axis through G.
#[derive(Clone, Debug, PartialEq)]
pub struct Sails {
    /// Number of sails (paper: two, above and below the hull); 0 for a bare hull.
    pub count: u32,
    /// Chord, m.
    pub chord_m: f64,
    /// Span (height) of one sail, m.
    pub span_m: f64,
    /// Maximum thickness, m.
    pub thickness_m: f64,
    /// Pivot position along the chord from the leading edge, fraction of chord.
    pub pivot_frac: f64,
    /// Mechanical limit of the sail angle relative to the hull, rad.
    pub max_angle_rad: f64,
    /// Slew-rate limit of the sail angle, rad/s.
    pub max_rate_rad_s: f64,
    /// Stall angle of attack of the sail, rad.
    pub stall_rad: f64,
}

impl Sails {
    /// Planform area of all sails together, m^2.
    pub fn area_m2(&self) -> f64 {
        self.count as f64 * self.chord_m * self.span_m
    }
    /// Geometric aspect ratio of one sail (span / chord).
    pub fn aspect_ratio(&self) -> f64 {
        self.span_m / self.chord_m
    }
}

/// Fixed vertical tail fins, all alike, aligned with the hull axis (a
/// tethered aerostat's weathervane: without them the hull's Munk moment
/// turns it broadside to the wind). Their aerodynamics are part of the
/// design's table; their yaw damping enters the equations of motion.
#[derive(Clone, Debug, PartialEq)]
pub struct Fins {
    /// Number of fins in the yaw plane (upper and lower: two); 0 for none.
    pub count: u32,
    /// Chord and span of one fin, m.
    pub chord_m: f64,
    pub span_m: f64,
    /// Maximum thickness, m.
    pub thickness_m: f64,
    /// Leading edge of the fin root from the nose, m.
    pub le_from_nose_m: f64,
    /// Stall angle of attack, rad.
    pub stall_rad: f64,
}

impl Fins {
    /// No fins (the paper's aerostat).
    pub fn none() -> Self {
        Self {
            count: 0,
            chord_m: 2.5,
            span_m: 2.2,
            thickness_m: 0.15,
            le_from_nose_m: 9.3,
            stall_rad: 25f64.to_radians(),
        }
    }
    /// Planform area of all fins together, m^2.
    pub fn area_m2(&self) -> f64 {
        self.count as f64 * self.chord_m * self.span_m
    }
    /// Distance from G aft to the fins' quarter chord, m.
    pub fn arm_m(&self, hull: &Hull) -> f64 {
        self.le_from_nose_m + 0.25 * self.chord_m - hull.cg_from_nose_m
    }
}

/// The two lateral engines, left (F1) and right (F2).
#[derive(Clone, Debug, PartialEq)]
pub struct Engines {
    /// Lateral distance of each engine from the hull axis, m.
    pub arm_m: f64,
    /// Thrust limit of one engine, N.
    pub max_thrust_n: f64,
    /// Whether an engine can push backwards (thrust down to -max_thrust_n).
    pub reversible: bool,
    /// Propeller disk area of one engine, m^2 (momentum theory).
    pub disk_area_m2: f64,
    /// Electrical-to-propulsive efficiency, 0..1.
    pub efficiency: f64,
    /// Thrust slew-rate limit, N/s.
    pub slew_n_per_s: f64,
}

impl Engines {
    /// Lowest thrust an engine can give, N.
    pub fn min_thrust_n(&self) -> f64 {
        if self.reversible {
            -self.max_thrust_n
        } else {
            0.0
        }
    }
}

/// A complete aerostat design.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    pub hull: Hull,
    pub sails: Sails,
    pub fins: Fins,
    pub engines: Engines,
    /// Flight altitude, m (sets density and turbulence scales).
    pub altitude_m: f64,
    /// Total mass, kg, or `None` for neutral buoyancy (rho(h) times hull volume).
    pub mass_kg: Option<f64>,
    /// Payload concentrated at G, kg; part of the total mass.
    pub payload_kg: f64,
    /// Whether added mass and inertia of the surrounding air are modelled.
    pub added_mass: bool,
}

impl Design {
    /// The paper's reference aerostat (section 3) with skysail's default
    /// sail limits and engines.
    pub fn reference() -> Self {
        Self {
            hull: Hull {
                semi_length_m: 6.0,
                semi_diameter_m: 1.5,
                cg_from_nose_m: 5.75,
            },
            sails: Sails {
                count: 2,
                chord_m: 2.97,
                span_m: 1.995,
                thickness_m: 0.551,
                pivot_frac: 0.15,
                max_angle_rad: 30f64.to_radians(),
                max_rate_rad_s: 40f64.to_radians(),
                stall_rad: 25f64.to_radians(),
            },
            fins: Fins::none(),
            engines: Engines {
                arm_m: 2.5,
                max_thrust_n: 80.0,
                reversible: true,
                disk_area_m2: 0.5,
                efficiency: 0.65,
                slew_n_per_s: 200.0,
            },
            altitude_m: 100.0,
            mass_kg: None,
            payload_kg: 10.0,
            added_mass: true,
        }
    }
}
