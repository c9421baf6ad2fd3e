//! `assessment.json`: every receiver against DIN 4150-3 or a user limit.

use super::*;

/// The assessment of one receiver.
#[derive(Debug, Clone)]
pub(crate) struct ReceiverAssessment {
    pub receiver: String,
    pub component: &'static str,
    pub result: Result<Assessment, AssessError>,
}

/// The assessment of every receiver against the configuration's DIN 4150-3
/// class or user limit.
pub(super) struct Assessed {
    /// The configured DIN 4150-3 line.
    pub(super) line: Option<u64>,
    pub(super) class: Option<BuildingClass>,
    pub(super) user_limit_mm_s: Option<f64>,
    /// Why nothing was assessed.
    pub(super) note: Option<String>,
    pub(super) receivers: Vec<ReceiverAssessment>,
}

impl Assessed {
    pub(super) fn of(config: &ScenarioRecord, receivers: &[ReceiverPpv]) -> Self {
        let cfg = config.assessment.as_ref();
        let line = cfg.map(|a| u64::from(a.din4150_class));
        let class = cfg.and_then(|a| BuildingClass::from_line(a.din4150_class));
        let user_limit_mm_s = cfg.and_then(|a| a.user_limit_mm_s);
        let note = match (class, user_limit_mm_s) {
            (None, None) => Some(format!(
                "no DIN 4150-3 class (din4150_class = {:?}) and no user limit in the configuration",
                line
            )),
            _ => None,
        };
        let mut assessed = Vec::new();
        if note.is_none() {
            for r in receivers {
                let k = (0..3)
                    .max_by(|&a, &b| r.ppv_mm_s[a].total_cmp(&r.ppv_mm_s[b]))
                    .unwrap_or(2);
                assessed.push(ReceiverAssessment {
                    receiver: r.name.clone(),
                    component: COMPONENTS[k],
                    result: analysis::assess(
                        r.ppv_mm_s[k],
                        r.f_dom_hz[k],
                        class.unwrap_or(BuildingClass::Dwelling),
                        user_limit_mm_s,
                    ),
                });
            }
        }
        Assessed {
            line,
            class,
            user_limit_mm_s,
            note,
            receivers: assessed,
        }
    }

    /// `assessment.json`.
    pub(super) fn json(&self) -> Result<String, ResultsError> {
        let aj = json!({
            "description": "per receiver: the component with the largest PPV, its dominant frequency, the DIN 4150-3 guideline value of the building class at that frequency (or the user limit when set)",
            "din4150_class": self.line,
            "building_class": self.class,
            "user_limit_mm_s": self.user_limit_mm_s,
            "note": self.note,
            "receivers": self.receivers.iter().map(|a| match &a.result {
                Ok(s) => json!({
                    "name": a.receiver, "component": a.component, "ppv_mm_s": s.ppv_mm_s,
                    "f_hz": s.f_hz, "limit_mm_s": s.limit_mm_s, "user_limit": s.user_limit,
                    "margin_mm_s": s.margin_mm_s, "ratio": s.ratio, "pass": s.pass,
                }),
                Err(why) => json!({"name": a.receiver, "component": a.component, "error": why.to_string()}),
            }).collect::<Vec<_>>(),
        });
        Ok(serde_json::to_string_pretty(&aj)? + "\n")
    }
}
