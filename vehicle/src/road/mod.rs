//! The road model: local obstacles (plateau, sine hump, circular hump,
//! measured CSV profile), optional ISO 8608 roughness on two wheel tracks, and
//! the tyre contact filter.
//!
//! `Road::height_m(s_m, lateral_x_m, side)` is the sum of every obstacle whose
//! band contains `lateral_x_m` (obstacles without band: all x) plus the
//! roughness of the wheel track selected by `side` (the wheel's side of the
//! vehicle: left wheels roll on the left track, right wheels on the right).
//! Heights are in m, positive up, relative to the flat road.

mod roughness;
mod shape;
mod spec;
mod tyre;

use std::path::{Path, PathBuf};

use thiserror::Error;

pub use roughness::{N0_CYCLES_M, Track, class_gd_n0_m3, iso_psd_m3};
pub use shape::Shape;
pub use spec::{Band, IsoClass, ObstacleKeyError, ObstacleSpec, RoadSpec, RoughnessSpec};
pub use tyre::TyreContact;

use crate::error::ValidationError;
use crate::model::Side;

/// Error building a road.
#[derive(Debug, Error)]
pub enum RoadError {
    /// A value of the road description is out of range.
    #[error("road: {0}")]
    Invalid(#[from] ValidationError),
    /// A measured profile file could not be read.
    #[error("road: {key}: cannot read profile file {path}: {source}")]
    Io {
        /// Key path of the obstacle's `file`.
        key: String,
        /// Resolved path.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A measured profile file has a bad row or header.
    #[error("road: {key}: profile file {path}, line {line}: {message}")]
    Csv {
        /// Key path of the obstacle's `file`.
        key: String,
        /// Resolved path.
        path: PathBuf,
        /// 1-based line number in the file.
        line: u64,
        /// What is wrong.
        message: String,
    },
}

/// One built obstacle.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// Start position along the road, m.
    pub start_m: f64,
    /// Lateral band (none: whole width).
    pub band: Option<Band>,
    /// Shape in local coordinates.
    pub shape: Shape,
}

/// A built road, ready to be sampled.
#[derive(Debug, Clone, Default)]
pub struct Road {
    obstacles: Vec<Obstacle>,
    /// (left, right) roughness tracks.
    tracks: Option<(Track, Track)>,
}

impl Road {
    /// A flat road.
    pub fn flat() -> Road {
        Road::default()
    }

    /// Validates and builds a road; measured profile paths are resolved
    /// relative to `base_dir`.
    pub fn build(spec: &RoadSpec, base_dir: &Path) -> Result<Road, RoadError> {
        spec.validate()?;
        let mut obstacles = Vec::with_capacity(spec.obstacles.len());
        for (i, o) in spec.obstacles.iter().enumerate() {
            let shape = match o {
                ObstacleSpec::Plateau {
                    height_m,
                    up_ramp_m,
                    top_m,
                    down_ramp_m,
                    ..
                } => Shape::Plateau {
                    h: *height_m,
                    r1: *up_ramp_m,
                    top: *top_m,
                    r2: *down_ramp_m,
                },
                ObstacleSpec::SineHump {
                    length_m, height_m, ..
                } => Shape::SineHump {
                    h: *height_m,
                    len: *length_m,
                },
                ObstacleSpec::CircularHump {
                    chord_m, height_m, ..
                } => Shape::Circular {
                    h: *height_m,
                    c: *chord_m,
                },
                ObstacleSpec::Measured { file, .. } => {
                    let key = format!("road.obstacle[{i}].file");
                    let (s, z) = read_profile_csv(&base_dir.join(file), &key)?;
                    Shape::measured(s, z)
                }
            };
            obstacles.push(Obstacle {
                start_m: o.start_m(),
                band: o.band(),
                shape,
            });
        }
        let extents: Vec<Option<(f64, f64)>> = obstacles
            .iter()
            .map(|o| {
                let (a, b) = o.shape.extent();
                Some((o.start_m + a, o.start_m + b))
            })
            .collect();
        spec::check_overlaps(&spec.obstacles, &extents)?;
        let tracks = spec.roughness.as_ref().map(|r| {
            let l = r.length_m;
            let n = roughness::grid_len(l, r.n_max_cycles_m);
            let k_min = (r.n_min_cycles_m * l).ceil() as usize;
            let k_max = (r.n_max_cycles_m * l).floor() as usize;
            let left = Track::synthesise(r.gd_n0(), l, n, k_min, k_max, r.seed, 0);
            let right = if r.same_seed_both_tracks {
                left.clone()
            } else {
                Track::synthesise(r.gd_n0(), l, n, k_min, k_max, r.seed, 1)
            };
            (left, right)
        });
        Ok(Road { obstacles, tracks })
    }

    /// Built obstacles.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The roughness track of a side, if the road has roughness.
    pub fn roughness_track(&self, side: Side) -> Option<&Track> {
        self.tracks
            .as_ref()
            .map(|(l, r)| if side == Side::Left { l } else { r })
    }

    /// Road height (m, up) at position `s_m` along the road, lateral position
    /// `lateral_x_m`, on the wheel track of `side`.
    pub fn height_m(&self, s_m: f64, lateral_x_m: f64, side: Side) -> f64 {
        let mut z = 0.0;
        for o in &self.obstacles {
            if o.band.is_none_or(|b| b.contains(lateral_x_m)) {
                z += o.shape.height(s_m - o.start_m);
            }
        }
        if let Some(t) = self.roughness_track(side) {
            z += t.height(s_m);
        }
        z
    }

    /// Antiderivative of the height along the road (m^2), for exact averages.
    fn integral(&self, s_m: f64, lateral_x_m: f64, side: Side) -> f64 {
        let mut z = 0.0;
        for o in &self.obstacles {
            if o.band.is_none_or(|b| b.contains(lateral_x_m)) {
                z += o.shape.integral(s_m - o.start_m);
            }
        }
        if let Some(t) = self.roughness_track(side) {
            z += t.integral(s_m);
        }
        z
    }

    /// Mean road height (m) over `[s_m - length_m/2, s_m + length_m/2]`.
    pub fn mean_height_m(&self, s_m: f64, lateral_x_m: f64, side: Side, length_m: f64) -> f64 {
        if length_m <= 0.0 {
            return self.height_m(s_m, lateral_x_m, side);
        }
        let h = 0.5 * length_m;
        (self.integral(s_m + h, lateral_x_m, side) - self.integral(s_m - h, lateral_x_m, side))
            / length_m
    }

    /// The road height the tyre sees under the contact model `tyre`, m.
    pub fn tyre_height_m(&self, s_m: f64, lateral_x_m: f64, side: Side, tyre: TyreContact) -> f64 {
        match tyre {
            TyreContact::Point => self.height_m(s_m, lateral_x_m, side),
            TyreContact::Footprint { length_m } => {
                self.mean_height_m(s_m, lateral_x_m, side, length_m)
            }
        }
    }
}

/// Reads a `s_m,z_m` CSV profile. Errors name the file and the 1-based line.
pub fn read_profile_csv(path: &Path, key: &str) -> Result<(Vec<f64>, Vec<f64>), RoadError> {
    let text = std::fs::read_to_string(path).map_err(|source| RoadError::Io {
        key: key.to_string(),
        path: path.to_path_buf(),
        source,
    })?;
    let err = |line: u64, message: String| RoadError::Csv {
        key: key.to_string(),
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let headers = rdr.headers().map_err(|e| err(1, e.to_string()))?.clone();
    if headers.len() != 2 || &headers[0] != "s_m" || &headers[1] != "z_m" {
        return Err(err(
            1,
            format!(
                "header must be `s_m,z_m`, found `{}`",
                headers.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let (mut s, mut z) = (Vec::new(), Vec::new());
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            err(line, e.to_string())
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() != 2 {
            return Err(err(
                line,
                format!("expected 2 fields (s_m,z_m), found {}", rec.len()),
            ));
        }
        let parse = |i: usize, name: &str| -> Result<f64, RoadError> {
            let v: f64 = rec[i]
                .parse()
                .map_err(|_| err(line, format!("{name} = `{}` is not a number", &rec[i])))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(line, format!("{name} = `{}` is not finite", &rec[i])))
            }
        };
        let sv = parse(0, "s_m")?;
        let zv = parse(1, "z_m")?;
        if let Some(&prev) = s.last()
            && sv <= prev
        {
            return Err(err(
                line,
                format!(
                    "s_m = {sv} is not greater than the previous s_m = {prev} (rows must be sorted, strictly increasing)"
                ),
            ));
        }
        s.push(sv);
        z.push(zv);
    }
    if s.len() < 2 {
        return Err(err(
            1,
            format!("at least 2 data rows needed, found {}", s.len()),
        ));
    }
    Ok((s, z))
}
