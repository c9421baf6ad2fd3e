//! A pass's `axle_loads.csv` as the plots and the spectra use it.

use super::*;
use crate::io::axle_loads::AxleLoads;

/// One axle's load history (kN), its static load and the spectrum of its
/// dynamic part.
pub(super) struct Axle {
    pub(super) label: String,
    pub(super) load_kn: Vec<f64>,
    pub(super) static_kn: f64,
    pub(super) spectrum: Option<analysis::Spectrum>,
}

/// A pass's `axle_loads.csv`, if it has one: a pass whose only vehicles
/// are external programs that did not report their axle loads has none
/// (no axle spectra, no axle plots).
pub(super) struct Axles {
    pub(super) time_s: Vec<f64>,
    pub(super) list: Vec<Axle>,
}

impl Axles {
    pub(super) fn read(pdir: &Path, p: &PassSummary) -> Result<Self, ResultsError> {
        let apath = pdir.join("axle_loads.csv");
        if !apath.exists() {
            return Ok(Axles {
                time_s: vec![],
                list: vec![],
            });
        }
        let loads = AxleLoads::read(&apath).map_err(ResultsError::AxleLoads)?;
        let dt_s = time_step(&apath, &loads.time_s)?;
        let mut list = Vec::new();
        for c in &loads.columns {
            let static_n = p
                .vehicles
                .iter()
                .find(|v| v.name == c.vehicle)
                .and_then(|v| v.static_axle_loads_n.as_ref()?.get(c.axle.checked_sub(1)?))
                .or(c.load_n.first())
                .copied()
                .unwrap_or(0.0);
            let dynamic: Vec<f64> = c.load_n.iter().map(|v| (v - static_n) / 1000.0).collect();
            list.push(Axle {
                label: format!("{}_axle{}", c.vehicle, c.axle),
                load_kn: c.load_n.iter().map(|v| v / 1000.0).collect(),
                static_kn: static_n / 1000.0,
                spectrum: analysis::amplitude_spectrum(&dynamic, dt_s, Window::Hann).ok(),
            });
        }
        Ok(Axles {
            time_s: loads.time_s,
            list,
        })
    }
}
