//! Serde types of the road description (`[road]` in a scenario file) and their
//! validation with key paths.
//!
//! ```toml
//! [road]
//! # local obstacles; positions along the road (y), start of the obstacle
//! [[road.obstacle]]
//! kind = "plateau"            # trapezoid
//! start_m = 20.0
//! height_m = 0.054
//! up_ramp_m = 0.3
//! top_m = 1.3
//! down_ramp_m = 0.3
//!
//! [[road.obstacle]]
//! kind = "sine-hump"          # raised cosine h/2 (1 - cos(2 pi u / L))
//! start_m = 60.0
//! length_m = 0.42
//! height_m = 0.05
//! band = { x_min_m = 0.0, x_max_m = 2.0 }   # only wheels with x in [0, 2] m
//!
//! [[road.obstacle]]
//! kind = "circular-hump"      # circular segment
//! start_m = 80.0
//! chord_m = 3.7
//! height_m = 0.1
//!
//! [[road.obstacle]]
//! kind = "measured"           # CSV with header `s_m,z_m`, s relative to start_m
//! start_m = 100.0
//! file = "profiles/hump.csv"  # relative to the base directory given to Road::build
//!
//! [road.roughness]            # optional ISO 8608 global unevenness
//! class = "C"                 # or gd_n0_m3 = 256e-6 (exactly one of the two)
//! seed = 42
//! length_m = 1024.0           # period of the synthesised profile (default 1024)
//! n_min_cycles_m = 0.011      # default 0.011
//! n_max_cycles_m = 2.83       # default 2.83
//! same_seed_both_tracks = false   # default false: left/right independent
//! ```
//!
//! Obstacles without `band` lie across the whole road width. Obstacles whose
//! along-road extents overlap (touching is fine) and whose bands overlap are
//! an error.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::{ValidationError, finite, non_negative, positive};

/// A lateral band `x_min_m <= x <= x_max_m` (m, road x axis) of the road.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Band {
    /// Lower lateral bound, m.
    pub x_min_m: f64,
    /// Upper lateral bound, m.
    pub x_max_m: f64,
}

impl Band {
    /// Whether lateral position `x` (m) is in the band (bounds included).
    pub fn contains(&self, x: f64) -> bool {
        x >= self.x_min_m && x <= self.x_max_m
    }
}

/// Kind of a local obstacle (`kind = "plateau"` etc.).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObstacleKind {
    /// Trapezoid / plateau.
    Plateau,
    /// Raised-cosine short hump.
    SineHump,
    /// Circular hump.
    CircularHump,
    /// Measured CSV profile.
    Measured,
}

/// The flat form of an `[[road.obstacle]]` table as written. It is read as a
/// plain struct (not an internally tagged enum) so that TOML errors keep the
/// line and column of the offending key; [`ObstacleSpec`] is built from it,
/// rejecting keys that do not belong to the kind.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleFile {
    /// Obstacle kind.
    pub kind: ObstacleKind,
    /// Start position along the road, m.
    pub start_m: f64,
    /// Lateral band (optional).
    pub band: Option<Band>,
    /// Height, m (plateau, sine-hump, circular-hump).
    pub height_m: Option<f64>,
    /// Up-ramp length, m (plateau).
    pub up_ramp_m: Option<f64>,
    /// Flat-top length, m (plateau).
    pub top_m: Option<f64>,
    /// Down-ramp length, m (plateau).
    pub down_ramp_m: Option<f64>,
    /// Length, m (sine-hump).
    pub length_m: Option<f64>,
    /// Chord length, m (circular-hump).
    pub chord_m: Option<f64>,
    /// CSV path (measured).
    pub file: Option<PathBuf>,
}

/// An `[[road.obstacle]]` table whose keys do not fit its kind.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ObstacleKeyError {
    /// A key of another kind.
    #[error(
        "key `{key}` does not belong to kind = \"{kind}\" (its keys: start_m, band, {})",
        keys.join(", ")
    )]
    Foreign {
        /// The key.
        key: &'static str,
        /// The obstacle's kind.
        kind: &'static str,
        /// The kind's own keys.
        keys: &'static [&'static str],
    },
    /// A key the kind needs is missing.
    #[error("key `{key}` is required for kind = \"{kind}\"")]
    Missing {
        /// The key.
        key: &'static str,
        /// The obstacle's kind.
        kind: &'static str,
    },
}

impl ObstacleKind {
    /// The kind as `kind = "..."` names it.
    pub fn name(self) -> &'static str {
        match self {
            ObstacleKind::Plateau => "plateau",
            ObstacleKind::SineHump => "sine-hump",
            ObstacleKind::CircularHump => "circular-hump",
            ObstacleKind::Measured => "measured",
        }
    }
}

impl TryFrom<ObstacleFile> for ObstacleSpec {
    type Error = ObstacleKeyError;

    fn try_from(f: ObstacleFile) -> Result<ObstacleSpec, ObstacleKeyError> {
        let kind = f.kind.name();
        let keys: &'static [&'static str] = match f.kind {
            ObstacleKind::Plateau => &["height_m", "up_ramp_m", "top_m", "down_ramp_m"],
            ObstacleKind::SineHump => &["length_m", "height_m"],
            ObstacleKind::CircularHump => &["chord_m", "height_m"],
            ObstacleKind::Measured => &["file"],
        };
        let present = [
            ("height_m", f.height_m.is_some()),
            ("up_ramp_m", f.up_ramp_m.is_some()),
            ("top_m", f.top_m.is_some()),
            ("down_ramp_m", f.down_ramp_m.is_some()),
            ("length_m", f.length_m.is_some()),
            ("chord_m", f.chord_m.is_some()),
            ("file", f.file.is_some()),
        ];
        for (key, is) in present {
            if is && !keys.contains(&key) {
                return Err(ObstacleKeyError::Foreign { key, kind, keys });
            }
            if !is && keys.contains(&key) {
                return Err(ObstacleKeyError::Missing { key, kind });
            }
        }
        let (start_m, band) = (f.start_m, f.band);
        let v = |x: Option<f64>| x.unwrap_or(f64::NAN);
        Ok(match f.kind {
            ObstacleKind::Plateau => ObstacleSpec::Plateau {
                start_m,
                band,
                height_m: v(f.height_m),
                up_ramp_m: v(f.up_ramp_m),
                top_m: v(f.top_m),
                down_ramp_m: v(f.down_ramp_m),
            },
            ObstacleKind::SineHump => ObstacleSpec::SineHump {
                start_m,
                band,
                length_m: v(f.length_m),
                height_m: v(f.height_m),
            },
            ObstacleKind::CircularHump => ObstacleSpec::CircularHump {
                start_m,
                band,
                chord_m: v(f.chord_m),
                height_m: v(f.height_m),
            },
            ObstacleKind::Measured => ObstacleSpec::Measured {
                start_m,
                band,
                file: f.file.unwrap_or_default(),
            },
        })
    }
}

/// A local obstacle. `start_m` is where it begins along the road (m, y axis);
/// `band` restricts it to a lateral band (none: whole width). Read from the
/// flat [`ObstacleFile`] form; written with `kind` as a tag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", try_from = "ObstacleFile")]
pub enum ObstacleSpec {
    /// Trapezoid / plateau.
    Plateau {
        /// Start position along the road, m.
        start_m: f64,
        /// Lateral band (optional).
        band: Option<Band>,
        /// Height of the flat top, m.
        height_m: f64,
        /// Up-ramp length, m (0: vertical step).
        up_ramp_m: f64,
        /// Flat-top length, m.
        top_m: f64,
        /// Down-ramp length, m (0: vertical step).
        down_ramp_m: f64,
    },
    /// Short sinusoidal hump, raised cosine `h/2 (1 - cos(2 pi u / L))`.
    SineHump {
        /// Start position along the road, m.
        start_m: f64,
        /// Lateral band (optional).
        band: Option<Band>,
        /// Length, m.
        length_m: f64,
        /// Height, m.
        height_m: f64,
    },
    /// Circular hump (circular segment).
    CircularHump {
        /// Start position along the road, m.
        start_m: f64,
        /// Lateral band (optional).
        band: Option<Band>,
        /// Chord length, m.
        chord_m: f64,
        /// Height, m (at most half the chord).
        height_m: f64,
    },
    /// Measured profile from a CSV file with header `s_m,z_m` (s relative to
    /// `start_m`, strictly increasing; linear interpolation; zero outside).
    Measured {
        /// Start position along the road, m (added to the file's s values).
        start_m: f64,
        /// Lateral band (optional).
        band: Option<Band>,
        /// CSV path, relative to the base directory given to `Road::build`.
        file: PathBuf,
    },
}

impl ObstacleSpec {
    /// Its kind.
    pub fn kind(&self) -> ObstacleKind {
        match self {
            ObstacleSpec::Plateau { .. } => ObstacleKind::Plateau,
            ObstacleSpec::SineHump { .. } => ObstacleKind::SineHump,
            ObstacleSpec::CircularHump { .. } => ObstacleKind::CircularHump,
            ObstacleSpec::Measured { .. } => ObstacleKind::Measured,
        }
    }

    /// Start position, m.
    pub fn start_m(&self) -> f64 {
        match self {
            ObstacleSpec::Plateau { start_m, .. }
            | ObstacleSpec::SineHump { start_m, .. }
            | ObstacleSpec::CircularHump { start_m, .. }
            | ObstacleSpec::Measured { start_m, .. } => *start_m,
        }
    }

    /// Lateral band, if any.
    pub fn band(&self) -> Option<Band> {
        match self {
            ObstacleSpec::Plateau { band, .. }
            | ObstacleSpec::SineHump { band, .. }
            | ObstacleSpec::CircularHump { band, .. }
            | ObstacleSpec::Measured { band, .. } => *band,
        }
    }

    /// Validates the obstacle; `key` is its key path, e.g. `road.obstacle[0]`.
    pub fn validate(&self, key: &str) -> Result<(), ValidationError> {
        let k = |f: &str| format!("{key}.{f}");
        finite(&k("start_m"), self.start_m())?;
        if let Some(b) = self.band() {
            finite(&k("band.x_min_m"), b.x_min_m)?;
            finite(&k("band.x_max_m"), b.x_max_m)?;
            if b.x_max_m <= b.x_min_m {
                return Err(ValidationError::new(
                    k("band.x_max_m"),
                    b.x_max_m,
                    format!("> band.x_min_m = {}", b.x_min_m),
                ));
            }
        }
        match self {
            ObstacleSpec::Plateau {
                height_m,
                up_ramp_m,
                top_m,
                down_ramp_m,
                ..
            } => {
                finite(&k("height_m"), *height_m)?;
                non_negative(&k("up_ramp_m"), *up_ramp_m)?;
                non_negative(&k("top_m"), *top_m)?;
                non_negative(&k("down_ramp_m"), *down_ramp_m)?;
                let total = up_ramp_m + top_m + down_ramp_m;
                if total <= 0.0 {
                    return Err(ValidationError::new(
                        k("top_m"),
                        top_m,
                        "up_ramp_m + top_m + down_ramp_m > 0",
                    ));
                }
            }
            ObstacleSpec::SineHump {
                length_m, height_m, ..
            } => {
                positive(&k("length_m"), *length_m)?;
                finite(&k("height_m"), *height_m)?;
            }
            ObstacleSpec::CircularHump {
                chord_m, height_m, ..
            } => {
                positive(&k("chord_m"), *chord_m)?;
                positive(&k("height_m"), *height_m)?;
                if *height_m > 0.5 * chord_m {
                    return Err(ValidationError::new(
                        k("height_m"),
                        height_m,
                        format!("<= chord_m / 2 = {}", 0.5 * chord_m),
                    ));
                }
            }
            ObstacleSpec::Measured { file, .. } => {
                if file.as_os_str().is_empty() {
                    return Err(ValidationError::new(k("file"), "\"\"", "a CSV file path"));
                }
            }
        }
        Ok(())
    }

    /// Along-road extent `[begin, end]`, m, for the analytic shapes (None for measured).
    pub fn analytic_extent_m(&self) -> Option<(f64, f64)> {
        let s = self.start_m();
        match self {
            ObstacleSpec::Plateau {
                up_ramp_m,
                top_m,
                down_ramp_m,
                ..
            } => Some((s, s + up_ramp_m + top_m + down_ramp_m)),
            ObstacleSpec::SineHump { length_m, .. } => Some((s, s + length_m)),
            ObstacleSpec::CircularHump { chord_m, .. } => Some((s, s + chord_m)),
            ObstacleSpec::Measured { .. } => None,
        }
    }
}

/// ISO 8608 road class (geometric-mean values, A = 16e-6 m^3, x4 per class).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum IsoClass {
    /// 16e-6 m^3.
    A,
    /// 64e-6 m^3.
    B,
    /// 256e-6 m^3.
    C,
    /// 1024e-6 m^3.
    D,
    /// 4096e-6 m^3.
    E,
    /// 16384e-6 m^3.
    F,
    /// 65536e-6 m^3.
    G,
    /// 262144e-6 m^3.
    H,
}

impl IsoClass {
    /// `G_d(n0)`, m^3.
    pub fn gd_n0_m3(self) -> f64 {
        super::roughness::class_gd_n0_m3(self as usize)
    }
}

fn default_length() -> f64 {
    1024.0
}
fn default_n_min() -> f64 {
    0.011
}
fn default_n_max() -> f64 {
    2.83
}

/// ISO 8608 global unevenness (see [`super::roughness`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoughnessSpec {
    /// Road class (give this or `gd_n0_m3`).
    pub class: Option<IsoClass>,
    /// `G_d(n0)` in m^3 (give this or `class`).
    pub gd_n0_m3: Option<f64>,
    /// Random seed of the phases.
    pub seed: u64,
    /// Period (length) of the synthesised profile, m.
    #[serde(default = "default_length")]
    pub length_m: f64,
    /// Lowest spatial frequency synthesised, cycles/m.
    #[serde(default = "default_n_min")]
    pub n_min_cycles_m: f64,
    /// Highest spatial frequency synthesised, cycles/m.
    #[serde(default = "default_n_max")]
    pub n_max_cycles_m: f64,
    /// Use the same profile on the left and right wheel tracks.
    #[serde(default)]
    pub same_seed_both_tracks: bool,
}

impl RoughnessSpec {
    /// `G_d(n0)` in m^3 (after validation exactly one source is given).
    pub fn gd_n0(&self) -> f64 {
        self.gd_n0_m3
            .or(self.class.map(IsoClass::gd_n0_m3))
            .unwrap_or(0.0)
    }

    /// Validates; `key` is the key path, e.g. `road.roughness`.
    pub fn validate(&self, key: &str) -> Result<(), ValidationError> {
        let k = |f: &str| format!("{key}.{f}");
        match (self.class, self.gd_n0_m3) {
            (Some(_), Some(v)) => {
                return Err(ValidationError::new(
                    k("gd_n0_m3"),
                    v,
                    "absent when `class` is given",
                ));
            }
            (None, None) => {
                return Err(ValidationError::new(
                    k("class"),
                    "missing",
                    "one of `class` (\"A\"..\"H\") or `gd_n0_m3` (> 0)",
                ));
            }
            (None, Some(v)) => {
                positive(&k("gd_n0_m3"), v)?;
            }
            (Some(_), None) => {}
        }
        let l = positive(&k("length_m"), self.length_m)?;
        let n_min = positive(&k("n_min_cycles_m"), self.n_min_cycles_m)?;
        let n_max = positive(&k("n_max_cycles_m"), self.n_max_cycles_m)?;
        if n_max <= n_min {
            return Err(ValidationError::new(
                k("n_max_cycles_m"),
                n_max,
                format!("> n_min_cycles_m = {n_min}"),
            ));
        }
        if n_max > 100.0 {
            return Err(ValidationError::new(
                k("n_max_cycles_m"),
                n_max,
                "<= 100 cycles/m",
            ));
        }
        if (n_max * l).floor() < (n_min * l).ceil() || (n_min * l).ceil() < 1.0 {
            return Err(ValidationError::new(
                k("length_m"),
                l,
                format!(
                    "long enough to hold a harmonic k / length_m in [{n_min}, {n_max}] cycles/m (k >= 1)"
                ),
            ));
        }
        if super::roughness::grid_len(l, n_max) > (1 << 24) {
            return Err(ValidationError::new(
                k("length_m"),
                l,
                "length_m * n_max_cycles_m * 8 <= 2^24 grid points",
            ));
        }
        Ok(())
    }
}

/// The road: local obstacles on a flat road plus optional global roughness.
/// `Default` is a flat road.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSpec {
    /// Local obstacles (`[[road.obstacle]]`).
    #[serde(default, rename = "obstacle")]
    pub obstacles: Vec<ObstacleSpec>,
    /// Global unevenness (`[road.roughness]`).
    #[serde(default)]
    pub roughness: Option<RoughnessSpec>,
}

impl RoadSpec {
    /// Validates every value (key paths start with `road.`). Overlaps involving
    /// measured profiles are checked by `Road::build`, once the file is read.
    pub fn validate(&self) -> Result<(), ValidationError> {
        for (i, o) in self.obstacles.iter().enumerate() {
            o.validate(&format!("road.obstacle[{i}]"))?;
        }
        if let Some(r) = &self.roughness {
            r.validate("road.roughness")?;
        }
        let extents: Vec<Option<(f64, f64)>> = self
            .obstacles
            .iter()
            .map(|o| o.analytic_extent_m())
            .collect();
        check_overlaps(&self.obstacles, &extents)
    }
}

fn bands_overlap(a: Option<Band>, b: Option<Band>) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a.x_min_m < b.x_max_m && b.x_min_m < a.x_max_m,
        _ => true,
    }
}

/// Errors on the first pair of obstacles overlapping along the road and across it.
pub(crate) fn check_overlaps(
    obs: &[ObstacleSpec],
    extents: &[Option<(f64, f64)>],
) -> Result<(), ValidationError> {
    for i in 0..obs.len() {
        for j in (i + 1)..obs.len() {
            let (Some(a), Some(b)) = (extents[i], extents[j]) else {
                continue;
            };
            if a.0 < b.1 && b.0 < a.1 && bands_overlap(obs[i].band(), obs[j].band()) {
                return Err(ValidationError::new(
                    format!("road.obstacle[{j}].start_m"),
                    obs[j].start_m(),
                    format!(
                        "an obstacle not overlapping road.obstacle[{i}] (which spans {} to {} m) on the same band",
                        a.0, a.1
                    ),
                ));
            }
        }
    }
    Ok(())
}
