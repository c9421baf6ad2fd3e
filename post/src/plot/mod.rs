//! PNG plots of results, drawn with plotters.
//!
//! Every function takes plain data (slices and the small structs of this
//! module) and an output path, writes one PNG and returns `Result`. Plots carry
//! a title, axis labels with units and a legend so that they can be read
//! without the data. Text is rendered with the DejaVu Sans font embedded from
//! `post/assets/fonts` (plotters' `ab_glyph` feature), so no system
//! font libraries are needed. Non-finite samples are skipped (and non-positive
//! ones on logarithmic axes); a plot with nothing left to draw is an error.

mod attenuation;
mod axle;
mod common;
mod dispersion;
mod field;
mod octave;
mod velocity;

pub use attenuation::{ExpCurve, PpvSeries, ppv_vs_distance};
pub use axle::{AxleLoad, AxleSpectrum, Marker, axle_load_history, axle_load_spectrum};
pub use common::PlotError;
pub use dispersion::{ModeCurve, SpeedLine, dispersion_curves};
pub use field::{FieldMap, Outline, field_map};
pub use octave::{LevelCurve, third_octave_plot};
pub use velocity::{ReceiverTrace, velocity_histories};
