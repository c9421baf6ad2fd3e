//! `spectra.csv`: amplitude spectra of the axle loads and the receivers.

use super::*;

/// `spectra.csv`: the amplitude spectra of each axle's dynamic load and of
/// each receiver component.
pub(super) fn spectra_csv(axles: &Axles, receivers: &[ReceiverPpv], rec: &Receivers) -> String {
    let mut comments = String::new();
    let mut body = String::from("series,freq_hz,amplitude\n");
    let mut add = |series: &str, s: &analysis::Spectrum| {
        let _ = writeln!(comments, "# {series}: {}", s.description());
        for (fr, a) in s.freq_hz.iter().zip(&s.amplitude) {
            let _ = writeln!(body, "{series},{},{}", f(*fr), f(*a));
        }
    };
    for a in &axles.list {
        if let Some(s) = &a.spectrum {
            add(&format!("{}_kn", a.label), s);
        }
    }
    for r in receivers {
        for c in COMPONENTS {
            if let Some(col) = rec.component(&r.name, c)
                && let Ok(s) = analysis::amplitude_spectrum(col, rec.dt_s, Window::Hann)
            {
                add(&format!("{}_v{c}_mm_s", r.name), &s);
            }
        }
    }
    format!(
        "# amplitude spectra (window hann) of each axle load minus its static load (kN) and each receiver velocity component (mm/s)\n{comments}{body}"
    )
}
