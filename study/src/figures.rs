//! The report's figures: thin adapters from the report's owned series to
//! the plot module's borrowed ones.

use roadvib::analysis::ExpFit;
use roadvib::plot::{self, AxleLoad, AxleSpectrum, ExpCurve, Marker, PpvSeries};
use std::path::Path;

/// Load histories (label, load kN, static kN) on the common time base `t` (s).
pub fn axle_histories(
    path: &Path,
    title: &str,
    t: &[f64],
    series: &[(String, Vec<f64>, f64)],
) -> Result<(), plot::PlotError> {
    let axles: Vec<AxleLoad<'_>> = series
        .iter()
        .map(|(label, load_kn, static_kn)| AxleLoad {
            label,
            load_kn,
            static_kn: *static_kn,
        })
        .collect();
    plot::axle_load_history(path, title, t, &axles)
}

/// Amplitude spectra (label, Hz, kN) with labelled markers (label, Hz).
pub fn spectra(
    path: &Path,
    title: &str,
    series: &[(String, Vec<f64>, Vec<f64>)],
    markers: &[(String, f64)],
) -> Result<(), plot::PlotError> {
    let axles: Vec<AxleSpectrum<'_>> = series
        .iter()
        .map(|(label, freq_hz, amplitude_kn)| AxleSpectrum {
            label,
            freq_hz,
            amplitude_kn,
        })
        .collect();
    let marks: Vec<Marker<'_>> = markers
        .iter()
        .map(|(label, f_hz)| Marker { label, f_hz: *f_hz })
        .collect();
    plot::axle_load_spectrum(path, title, &axles, &marks)
}

/// PPV (mm/s) against the distances `x_m` per series (label, PPV, fit).
pub fn ppv_distance(
    path: &Path,
    title: &str,
    x_m: &[f64],
    series: &[(String, Vec<f64>, Option<ExpFit>)],
) -> Result<(), plot::PlotError> {
    let passes: Vec<PpvSeries<'_>> = series
        .iter()
        .map(|(label, ppv_mm_s, fit)| PpvSeries {
            label,
            x_m,
            ppv_mm_s,
            fit: fit.map(|f| ExpCurve {
                a_per_m: f.a,
                b: f.b,
            }),
        })
        .collect();
    plot::ppv_vs_distance(path, title, &passes)
}
