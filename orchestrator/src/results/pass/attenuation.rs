//! `attenuation.json`: PPV against distance over the surface receivers
//! and its exponential and power-law fits.

use super::*;

/// Distinct surface receiver distances an attenuation fit needs: two
/// points determine both laws' two parameters exactly, so only a third
/// point tests the law.
pub const MIN_FIT_DISTANCES: usize = 3;

/// Attenuation fits of one component.
#[derive(Debug, Clone)]
pub(crate) enum CompFit {
    /// Fewer than [`MIN_FIT_DISTANCES`] distinct surface distances (reason).
    Skipped(String),
    /// The two fits (or why each failed).
    Fitted {
        exp: Result<ExpFit, FitError>,
        pow: Result<PowerFit, FitError>,
    },
}

/// PPV against x_m over the surface receivers and its two fits per
/// component.
pub(super) struct Attenuation {
    /// The surface receivers (indices into the pass's receivers), by x_m.
    pub(super) surface: Vec<usize>,
    pub(super) surface_x_m: Vec<f64>,
    pub(super) surface_ppv: [Vec<f64>; 3],
    pub(super) fits: [CompFit; 3],
}

impl Attenuation {
    pub(super) fn of(receivers: &[ReceiverPpv]) -> Self {
        let mut surface: Vec<usize> = (0..receivers.len())
            .filter(|&i| receivers[i].depth_m.abs() < 1e-9 && receivers[i].x_m.is_finite())
            .collect();
        // stable, as the sort of the receivers themselves was
        surface.sort_by(|&a, &b| receivers[a].x_m.total_cmp(&receivers[b].x_m));
        let surface_x_m: Vec<f64> = surface.iter().map(|&i| receivers[i].x_m).collect();
        let surface_ppv: [Vec<f64>; 3] =
            std::array::from_fn(|k| surface.iter().map(|&i| receivers[i].ppv_mm_s[k]).collect());
        let mut distinct = surface_x_m.clone();
        distinct.dedup();
        let fits: [CompFit; 3] = std::array::from_fn(|k| {
            if distinct.len() < MIN_FIT_DISTANCES {
                CompFit::Skipped(format!(
                    "{} distinct surface receiver distance(s); an attenuation fit needs at least {MIN_FIT_DISTANCES} (two points fit either law exactly, r² = 1 says nothing)",
                    distinct.len()
                ))
            } else {
                CompFit::Fitted {
                    exp: analysis::fit_exponential(&surface_x_m, &surface_ppv[k]),
                    pow: analysis::fit_power(&surface_x_m, &surface_ppv[k]),
                }
            }
        });
        Attenuation {
            surface,
            surface_x_m,
            surface_ppv,
            fits,
        }
    }

    /// The surface receivers, by x_m.
    pub(super) fn surface<'r>(&self, receivers: &'r [ReceiverPpv]) -> Vec<&'r ReceiverPpv> {
        self.surface.iter().map(|&i| &receivers[i]).collect()
    }

    /// `attenuation.json` of the pass's `receivers`.
    pub(super) fn json(&self, receivers: &[ReceiverPpv]) -> Result<String, ResultsError> {
        let names: Vec<&str> = self
            .surface
            .iter()
            .map(|&i| receivers[i].name.as_str())
            .collect();
        let mut att = serde_json::Map::new();
        att.insert(
            "description".into(),
            json!("PPV (mm/s) of the surface receivers against X = x_m (m): exponential ln(PPV) = a X + b, power PPV = a_coef X^-n; least squares in log space"),
        );
        att.insert("x_m".into(), json!(self.surface_x_m));
        att.insert("receivers".into(), json!(names));
        for (k, c) in COMPONENTS.iter().enumerate() {
            let ppv = &self.surface_ppv[k];
            let v = match &self.fits[k] {
                CompFit::Skipped(why) => json!({
                    "ppv_mm_s": ppv,
                    "skipped": why,
                    "exponential": {"skipped": why},
                    "power": {"skipped": why},
                }),
                CompFit::Fitted { exp, pow } => json!({
                    "ppv_mm_s": ppv,
                    "exponential": match exp {
                        Ok(e) => json!({"a": e.a, "b": e.b, "r2": e.r2}),
                        Err(why) => json!({"skipped": why.to_string()}),
                    },
                    "power": match pow {
                        Ok(p) => json!({"a_coef": p.a_coef, "n": p.n, "r2": p.r2}),
                        Err(why) => json!({"skipped": why.to_string()}),
                    },
                }),
            };
            att.insert((*c).into(), v);
        }
        Ok(serde_json::to_string_pretty(&Value::Object(att))? + "\n")
    }
}
