//! Physical loads and their grid discretisation.
//!
//! A [`WheelLoad`] is a vertical surface traction (force / footprint area)
//! over a rectangle. Its discretisation is a list of [`PointSource`]s on the
//! top row of vz nodes: the weight of node n is the footprint average of the
//! node's bilinear hat function, w_n = (1/A) integral over the footprint of
//! hat_n(x, y) dA. Because the hats sum to one everywhere the weights sum to
//! one (force conserved exactly), and because hats are continuous the
//! weights vary continuously with position (no jumps as a load crosses a
//! cell). A zero-size footprint degenerates to bilinear point-force weights.

/// Which wheel a load comes from: the vehicle (its number in the run) and
/// the wheel's index on that vehicle. Engines that keep a load's history
/// (the layered engine's wheel tracks) follow a wheel by it.
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct WheelId {
    /// The vehicle's number.
    pub vehicle: u32,
    /// The wheel's index on the vehicle (physics.md wheel order).
    pub wheel: u32,
}

/// A wheel load: vertical force over a rectangular footprint.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WheelLoad {
    /// The wheel it comes from.
    pub wheel: WheelId,
    /// Footprint centre, distance from the road centre line (m).
    pub x_m: f64,
    /// Footprint centre along the road (m).
    pub y_m: f64,
    /// Force (N); >= 0 pushes down.
    pub force_n: f64,
    /// Footprint size across the road (m); 0 = point force.
    pub footprint_x_m: f64,
    /// Footprint size along the road (m); 0 = point force.
    pub footprint_y_m: f64,
}

impl WheelLoad {
    /// Linear interpolation (force and position) between two loads of the
    /// same wheel (`self`'s identity is kept).
    pub fn lerp(&self, other: &WheelLoad, f: f64) -> WheelLoad {
        let l = |a: f64, b: f64| a + (b - a) * f;
        WheelLoad {
            wheel: self.wheel,
            x_m: l(self.x_m, other.x_m),
            y_m: l(self.y_m, other.y_m),
            force_n: l(self.force_n, other.force_n),
            footprint_x_m: l(self.footprint_x_m, other.footprint_x_m),
            footprint_y_m: l(self.footprint_y_m, other.footprint_y_m),
        }
    }
}

/// One grid point source: a fraction of a load on one node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointSource {
    /// Linear index in the padded field array (top-row vz node).
    pub index: usize,
    /// Node column index i (for the material coefficient).
    pub i: usize,
    /// Fraction of the force on this node.
    pub weight: f64,
}

/// Antiderivative of the unit hat function hat(u) = max(0, 1 - |u|).
fn hat_cdf(u: f64) -> f64 {
    if u <= -1.0 {
        0.0
    } else if u <= 0.0 {
        0.5 * (u + 1.0) * (u + 1.0)
    } else if u < 1.0 {
        1.0 - 0.5 * (1.0 - u) * (1.0 - u)
    } else {
        1.0
    }
}

/// The first and last node (at `origin + (n + offset) h`) that
/// [`weights_1d`] considers for the interval [c - w/2, c + w/2]: every node
/// it can give a weight lies in between.
pub fn node_span(c: f64, w: f64, origin: f64, offset: f64, h: f64) -> (i64, i64) {
    let u = (c - origin) / h - offset;
    let half = 0.5 * w / h;
    ((u - half).floor() as i64 - 1, (u + half).ceil() as i64 + 1)
}

/// 1D weights of nodes at `origin + (n + offset) h` for the interval
/// [c - w/2, c + w/2] (w = 0: point, bilinear). Returns (node n, weight),
/// n possibly negative or beyond the grid (the caller maps or drops).
pub fn weights_1d(c: f64, w: f64, origin: f64, offset: f64, h: f64) -> Vec<(i64, f64)> {
    let u = (c - origin) / h - offset; // position in node units
    let half = 0.5 * w / h;
    let (lo, hi) = node_span(c, w, origin, offset, h);
    let mut out = Vec::with_capacity((hi - lo + 1) as usize);
    for n in lo..=hi {
        let wgt = if half < 1e-12 {
            (1.0 - (u - n as f64).abs()).max(0.0)
        } else {
            let a = u - half - n as f64;
            let b = u + half - n as f64;
            (hat_cdf(b) - hat_cdf(a)) / (b - a)
        };
        if wgt > 0.0 {
            out.push((n, wgt));
        }
    }
    out
}
