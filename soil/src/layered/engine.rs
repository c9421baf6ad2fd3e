//! [`LayeredEngine`]: the thin-layer ground as a soil engine that is fed
//! wheel loads window by window, like the finite-difference
//! [`crate::Simulation`], and computes the receiver traces on demand.
//!
//! * The ground is the scenario's `[soil]` layers on a half-space (the last
//!   subgrade layer). The pavement layers, when given, are spread across
//!   the whole surface (a horizontally layered model cannot hold a strip of
//!   finite width).
//! * Damping: the `[soil.damping]` ratio as a causal constant-Q
//!   (Kjartansson) damping ratio in every layer, moduli exact at
//!   `ThinLayerOptions::damping_reference_hz`, whatever its kind; 0 for
//!   `kind = "none"`.
//! * Loads: one sample per coupling window (sample n at `n window_s`, the
//!   load at the start of window n; the end load of the last window is the
//!   last sample); point loads along the wheel paths (the footprint is not
//!   modelled). A load continues the wheel track of its wheel
//!   ([`crate::WheelId`]; of two loads with the same identity, the one at
//!   the track's index in the load list); a wheel new to the window, or one
//!   that jumps by more than [`TRACK_JUMP_M`] in it (a vehicle number
//!   reused by another vehicle), starts a new track (zero force before it
//!   appears, and after it disappears).
//! * Receivers: surface only (`depth_m = 0`); the traces are computed by
//!   [`super::receiver_velocities`] from every load since the last
//!   [`LayeredEngine::reset`], at the output interval (a whole number of
//!   windows), times `n window_s` from the reset.
//! * Boundaries: none (the horizontal extent is infinite); the FD extents
//!   (`x_extent_m`, `y_min_m`, `y_max_m`, `depth_m`) only bound the
//!   receivers.
//! * One-way only: [`LayeredEngine::surface_motion`] is zero (the engine does
//!   not know the surface motion until the end).

use std::time::Instant;

use super::{LayeredError, LayeredGround, MovingLoadOptions, ThinLayerOptions};
use super::{WheelHistories, WheelHistory, receiver_velocities_with};
use crate::load::{WheelId, WheelLoad};
use crate::output::{FootprintMotion, Trace};
use crate::spec::{DampingKind, Material, ReceiverSpec, SoilSpec, SpecError, validate_receivers};

/// A wheel that moves farther than this (m) within one window starts a new
/// wheel track (a different vehicle at the same index of the load list).
pub const TRACK_JUMP_M: f64 = 1.0;

/// The damping ratio the layered engine uses for `spec` (constant Q).
pub fn damping_ratio(spec: &SoilSpec) -> f64 {
    match spec.damping.kind {
        DampingKind::None => 0.0,
        DampingKind::Rayleigh | DampingKind::ConstantQ => spec.damping.ratio.unwrap_or(0.0),
    }
}

fn layered_err(e: LayeredError) -> SpecError {
    match e {
        LayeredError::Input {
            what,
            value,
            expected,
        } => SpecError::new(format!("soil ({what})"), value, expected),
        LayeredError::Eigen(m) => SpecError::new("soil", "layered ground", m),
    }
}

/// The ground the engine runs on: the pavement layers (if any) over the
/// subgrade, at the spec's damping, on the default thin-layer grading.
fn engine_ground(spec: &SoilSpec) -> Result<LayeredGround, SpecError> {
    ground_of(
        spec,
        spec.pavement.is_some(),
        damping_ratio(spec),
        ThinLayerOptions::default(),
    )
}

/// The layered ground of a (valid) spec: with `under_road` the pavement
/// layers over the subgrade, else the subgrade alone; the last subgrade
/// layer is the half-space. `damping_ratio` (constant Q) is the same in every layer.
pub fn ground_of(
    spec: &SoilSpec,
    under_road: bool,
    damping_ratio: f64,
    options: ThinLayerOptions,
) -> Result<LayeredGround, SpecError> {
    let mut mats: Vec<Material> = Vec::new();
    let mut th: Vec<f64> = Vec::new();
    if under_road {
        let Some(p) = &spec.pavement else {
            return Err(SpecError::new(
                "soil.pavement",
                "missing",
                "a [soil.pavement] table is needed for the ground under the road",
            ));
        };
        mats.extend(spec.pavement_materials()?);
        th.extend(p.layers.iter().map(|l| l.thickness_m));
    }
    mats.extend(spec.subgrade()?);
    th.extend(spec.layers.iter().map(|l| l.thickness_m));
    LayeredGround::new(&mats, &th, &[damping_ratio], options).map_err(layered_err)
}

/// Validates what the layered engine needs beyond [`SoilSpec::validate`]:
/// surface receivers only, `f_max_hz` below the Nyquist frequency of the
/// window.
pub fn validate_layered(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
) -> Result<(), SpecError> {
    spec.validate()?;
    validate_receivers(spec, receivers)?;
    for (i, r) in receivers.iter().enumerate() {
        if r.depth_m != 0.0 {
            return Err(SpecError::new(
                format!("receiver[{i}] ({}).depth_m", r.name),
                r.depth_m,
                "must be 0 with soil.engine = \"layered\" (surface receivers only)",
            ));
        }
    }
    let nyquist = 0.5 / window_s;
    if !(window_s.is_finite() && window_s > 0.0 && spec.f_max_hz <= nyquist) {
        return Err(SpecError::new(
            "soil.f_max_hz",
            spec.f_max_hz,
            format!(
                "must be <= 1 / (2 simulation.window_s) = {nyquist} Hz with soil.engine = \"layered\""
            ),
        ));
    }
    Ok(())
}

/// Cost numbers of the layered engine for one pass.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LayeredCost {
    /// Layers of the model (pavement spread over the whole surface, then the
    /// subgrade; the last is the half-space).
    pub layers: usize,
    /// Thin sublayers (with the PML) at `f_max_hz`, the largest eigenproblem.
    pub sublayers_at_f_max: usize,
    /// Frequencies solved (one eigenproblem each), estimated from the pass
    /// duration and the zero-padded tail.
    pub frequencies: usize,
    /// Load samples per wheel (one per window).
    pub samples: usize,
    /// Wall time of one eigenproblem at `f_max_hz` (s), when calibrated.
    pub eigen_s_at_f_max: Option<f64>,
    /// Estimated wall time of the flush (s): frequencies times the
    /// calibrated eigenproblem time, divided by the threads.
    pub estimated_wall_s: Option<f64>,
}

/// The cost of one pass of `duration_s` with the layered engine on `spec`;
/// `calibrate_threads` solves one eigenproblem at `f_max_hz` to estimate the
/// wall time over that many threads.
pub fn layered_cost(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
    duration_s: f64,
    calibrate_threads: Option<usize>,
) -> Result<LayeredCost, SpecError> {
    let ground = engine_ground(spec)?;
    let vs_min = ground.min_shear_speed();
    let opts = MovingLoadOptions::default();
    // Farthest receiver from the ends of the wheel paths (the model's y range).
    let rmax = receivers
        .iter()
        .flat_map(|r| {
            [spec.y_min_m, spec.y_max_m]
                .into_iter()
                .map(move |y| r.x_m.hypot(r.y_m - y))
        })
        .fold(1.0f64, f64::max);
    let tail = opts.tail_s.unwrap_or(2.0 * rmax / vs_min + 1.0);
    let frequencies = (spec.f_max_hz * (duration_s.max(0.0) + tail)).ceil() as usize;
    let (eigen, wall) = match calibrate_threads {
        Some(threads) => {
            let t = Instant::now();
            ground.response(spec.f_max_hz).map_err(layered_err)?;
            let e = t.elapsed().as_secs_f64();
            // Sublayers (and the cubic cost) fall with frequency; the mean
            // over the band is about a third of the top one.
            (
                Some(e),
                Some(e * frequencies as f64 / 3.0 / threads.max(1) as f64),
            )
        }
        None => (None, None),
    };
    Ok(LayeredCost {
        layers: ground.layers.len(),
        sublayers_at_f_max: ground.sublayer_count(spec.f_max_hz),
        frequencies,
        samples: (duration_s / window_s).round() as usize + 1,
        eigen_s_at_f_max: eigen,
        estimated_wall_s: wall,
    })
}

/// The thin-layer soil engine: accumulates wheel loads window by window and
/// computes the receiver velocities on [`Self::compute_traces`].
#[derive(Debug)]
pub struct LayeredEngine {
    ground: LayeredGround,
    receivers: Vec<ReceiverSpec>,
    window_s: f64,
    f_max_hz: f64,
    output_stride: usize,
    options: MovingLoadOptions,
    pool: Option<rayon::ThreadPool>,
    /// Every wheel track since the reset, `samples` samples each.
    tracks: Vec<WheelHistory>,
    /// The wheel of each track.
    track_wheel: Vec<WheelId>,
    /// Track of each index of the last load list.
    active: Vec<usize>,
    samples: usize,
    windows: u64,
    traces: Vec<Trace>,
}

impl LayeredEngine {
    /// Builds the engine for `spec` (pavement spread over the whole surface)
    /// and surface `receivers`, one load sample per `window_s`, the
    /// frequency sums over `threads` threads (0: rayon's default).
    pub fn build(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        threads: usize,
    ) -> Result<Self, SpecError> {
        validate_layered(spec, receivers, window_s)?;
        let ground = engine_ground(spec)?;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .ok();
        let output_stride = ((spec.output_interval_s / window_s).round() as usize).max(1);
        let mut engine = Self {
            ground,
            receivers: receivers.to_vec(),
            window_s,
            f_max_hz: spec.f_max_hz,
            output_stride,
            options: MovingLoadOptions::default(),
            pool,
            tracks: Vec::new(),
            track_wheel: Vec::new(),
            active: Vec::new(),
            samples: 0,
            windows: 0,
            traces: Vec::new(),
        };
        engine.reset();
        Ok(engine)
    }

    /// The layered ground (layers, options).
    pub fn ground(&self) -> &LayeredGround {
        &self.ground
    }

    /// Load sample interval (s): the coupling window.
    pub fn dt_s(&self) -> f64 {
        self.window_s
    }

    /// Soil time (s): windows advanced since the reset times `window_s`.
    pub fn time_s(&self) -> f64 {
        self.windows as f64 * self.window_s
    }

    /// The wheel tracks recorded since the reset (all of the same length).
    pub fn wheel_histories(&self) -> WheelHistories {
        WheelHistories {
            wheels: self.tracks.clone(),
        }
    }

    /// Back to rest: loads and traces forgotten, time 0.
    pub fn reset(&mut self) {
        self.tracks.clear();
        self.track_wheel.clear();
        self.active.clear();
        self.samples = 0;
        self.windows = 0;
        self.traces = self.empty_traces();
    }

    fn empty_traces(&self) -> Vec<Trace> {
        self.receivers
            .iter()
            .map(|r| Trace {
                name: r.name.clone(),
                x_m: r.x_m,
                y_m: r.y_m,
                depth_m: r.depth_m,
                time_s: Vec::new(),
                vx: Vec::new(),
                vy: Vec::new(),
                vz: Vec::new(),
            })
            .collect()
    }

    /// Records one coupling window: the loads at its start (recorded only
    /// for the first window after a reset) and at its end. The load lists
    /// may differ in length from window to window (vehicles coming and
    /// going); `start` and `end` correspond index by index.
    pub fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
    ) -> Result<(), LayeredError> {
        if start.len() != end.len() {
            return Err(LayeredError::input(
                "window loads",
                format!("{} start, {} end", start.len(), end.len()),
                "as many start as end loads",
            ));
        }
        for (i, l) in start.iter().chain(end).enumerate() {
            if !(l.x_m.is_finite() && l.y_m.is_finite() && l.force_n.is_finite()) {
                return Err(LayeredError::input(
                    format!("wheel load {i}"),
                    format!("({}, {}, {} N)", l.x_m, l.y_m, l.force_n),
                    "finite position and force",
                ));
            }
        }
        if self.samples == 0 {
            self.record(start);
        }
        self.record(end);
        self.windows += 1;
        Ok(())
    }

    fn record(&mut self, loads: &[WheelLoad]) {
        let n = self.samples;
        let mut used = vec![false; self.tracks.len()];
        let mut active = Vec::with_capacity(loads.len());
        for (i, l) in loads.iter().enumerate() {
            let fits = |t: usize| {
                let w = &self.tracks[t];
                !used[t]
                    && n > 0
                    && self.track_wheel[t] == l.wheel
                    && (w.x_m[n - 1] - l.x_m).hypot(w.y_m[n - 1] - l.y_m) <= TRACK_JUMP_M
            };
            let track = self
                .active
                .get(i)
                .copied()
                .filter(|&t| fits(t))
                .or_else(|| self.active.iter().copied().find(|&t| fits(t)));
            let t = match track {
                Some(t) => t,
                None => {
                    self.tracks.push(WheelHistory {
                        x_m: vec![l.x_m; n],
                        y_m: vec![l.y_m; n],
                        force_n: vec![0.0; n],
                    });
                    self.track_wheel.push(l.wheel);
                    used.push(false);
                    self.tracks.len() - 1
                }
            };
            used[t] = true;
            let w = &mut self.tracks[t];
            w.x_m.push(l.x_m);
            w.y_m.push(l.y_m);
            w.force_n.push(l.force_n);
            active.push(t);
        }
        for (t, w) in self.tracks.iter_mut().enumerate() {
            if !used[t] {
                let (x, y) = (w.x_m[n - 1], w.y_m[n - 1]);
                w.x_m.push(x);
                w.y_m.push(y);
                w.force_n.push(0.0);
            }
        }
        self.active = active;
        self.samples += 1;
    }

    /// Computes the receiver traces from every load since the reset (the
    /// expensive step: one thin-layer eigenproblem per frequency) and keeps
    /// them for [`Self::traces`].
    pub fn compute_traces(&mut self) -> Result<&[Trace], LayeredError> {
        let loaded = self
            .tracks
            .iter()
            .any(|w| w.force_n.iter().any(|&f| f != 0.0));
        let full: Vec<Trace> = if self.samples == 0 || self.receivers.is_empty() {
            self.empty_traces()
        } else if !loaded {
            let mut t = self.empty_traces();
            for tr in &mut t {
                tr.time_s = (0..self.samples)
                    .map(|n| n as f64 * self.window_s)
                    .collect();
                tr.vx = vec![0.0; self.samples];
                tr.vy = vec![0.0; self.samples];
                tr.vz = vec![0.0; self.samples];
            }
            t
        } else {
            let wheels = WheelHistories {
                wheels: self.tracks.clone(),
            };
            let run = || {
                receiver_velocities_with(
                    &self.ground,
                    &wheels,
                    &self.receivers,
                    self.window_s,
                    self.f_max_hz,
                    &self.options,
                )
            };
            match &self.pool {
                Some(p) => p.install(run)?,
                None => run()?,
            }
        };
        let k = self.output_stride;
        self.traces = full
            .into_iter()
            .map(|t| Trace {
                time_s: t.time_s.iter().step_by(k).copied().collect(),
                vx: t.vx.iter().step_by(k).copied().collect(),
                vy: t.vy.iter().step_by(k).copied().collect(),
                vz: t.vz.iter().step_by(k).copied().collect(),
                ..t
            })
            .collect();
        Ok(&self.traces)
    }

    /// The traces of the last [`Self::compute_traces`] (empty after a reset).
    pub fn traces(&self) -> &[Trace] {
        &self.traces
    }

    /// Surface motion under the given points: zero (one-way coupling only;
    /// the engine computes the ground's response at the end).
    pub fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion> {
        vec![
            FootprintMotion {
                uz_m: 0.0,
                vz_m_s: 0.0
            };
            points.len()
        ]
    }
}

/// Rayleigh-wave speed (m/s) of a homogeneous half-space of `m` (root of the
/// Rayleigh equation in (0, vs)).
pub fn rayleigh_speed(m: &Material) -> f64 {
    let eta2 = (m.vs / m.vp).powi(2);
    let f = |x: f64| x.powi(3) - 8.0 * x * x + 8.0 * (3.0 - 2.0 * eta2) * x - 16.0 * (1.0 - eta2);
    let (mut a, mut b) = (1e-9, 1.0 - 1e-12);
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        if f(a) * f(c) <= 0.0 {
            b = c;
        } else {
            a = c;
        }
    }
    m.vs * (0.5 * (a + b)).sqrt()
}

/// Frequencies (Hz) of `roadvib dispersion`: `f_min..=f_max` in steps of
/// `step` (all > 0).
pub fn frequency_grid(f_min_hz: f64, f_max_hz: f64, step_hz: f64) -> Vec<f64> {
    let n = ((f_max_hz - f_min_hz) / step_hz).floor() as usize;
    (0..=n).map(|i| f_min_hz + i as f64 * step_hz).collect()
}
