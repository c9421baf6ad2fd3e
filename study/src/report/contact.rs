//! Section 7: the contact variants, lift-off and the tyre footprint,
//! against linear point contact.

use super::super::data::{Pass, StudyResult};
use super::super::plan::{HUMP_PASS, Role};
use super::doc::Doc;
use super::format::{g, pct};
use super::{ReportError, find, first_pass, one};
use std::fmt::Write as _;

/// Section 7.
pub(super) fn contact_variants(doc: &mut Doc, st: &[StudyResult]) -> Result<(), ReportError> {
    doc.body.push_str(
        "\n## 7. Contact variants: lift-off and the tyre footprint\n\n\
         The seed's runs use `linear` point contact (the tyre may pull). `unilateral` lets a wheel \
         leave the road; the footprint filter averages the road over 0.25 m, as a tyre envelopes \
         a short obstacle. Each variant against the linear point-contact run on the same engine.\n",
    );
    let val_contact = find(st, Role::ValidationContact);
    let hump_contact = find(st, Role::HumpContact);
    let engine = val_contact.first().map(|s| s.study.engine);
    // baselines on the same engine
    let val_base = st
        .iter()
        .find(|s| {
            matches!(s.study.role, Role::Validation | Role::OtherEngine)
                && Some(s.study.engine) == engine
        })
        .ok_or(ReportError::NoContactBase)?;
    let hump_base = one(st, Role::Reducers)?;
    for (label, base, variants) in [
        (
            "validation pass (plateau, 30 km/h)",
            first_pass(val_base)?,
            val_contact,
        ),
        (
            "short hump (case 2, 36 km/h)",
            hump_base
                .pass(HUMP_PASS)
                .ok_or(ReportError::NoPass(HUMP_PASS))?,
            hump_contact,
        ),
    ] {
        let _ = writeln!(
            doc.body,
            "\n**{label}**\n\n| contact | front peak (kN) | front min (kN) | front airborne (s) | rear peak (kN) | {} |\n|---|---|---|---|---|{}",
            base.receivers
                .iter()
                .map(|r| format!("vz {} (mm/s)", r.name))
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(base.receivers.len())
        );
        let mut rows: Vec<(String, &Pass)> = vec![("linear, point".into(), base)];
        for v in &variants {
            rows.push((
                v.study
                    .what
                    .split(", ")
                    .last()
                    .unwrap_or(&v.study.id)
                    .to_string(),
                first_pass(v)?,
            ));
        }
        let mut max_change = 0.0f64;
        for (name, p) in &rows {
            let ax = &p.loads.vehicles[0].result.axles;
            let cells: Vec<String> = base
                .receivers
                .iter()
                .map(|r| {
                    let z = p.vz(&r.name);
                    if std::ptr::eq(*p, base) {
                        g(z)
                    } else {
                        max_change = max_change.max((z / base.vz(&r.name) - 1.0).abs());
                        format!("{} ({})", g(z), pct(z, base.vz(&r.name)))
                    }
                })
                .collect();
            let _ = writeln!(
                doc.body,
                "| {name} | {} | {} | {} | {} | {} |",
                g(ax[0].peak_n / 1e3),
                g(ax[0].min_n / 1e3),
                g(ax[0].lift_off.airborne_s),
                g(ax.get(1).map_or(f64::NAN, |a| a.peak_n / 1e3)),
                cells.join(" | ")
            );
        }
        let _ = writeln!(
            doc.body,
            "\nLargest change of PPV vz by a variant: {:.1}%.",
            100.0 * max_change
        );
    }
    Ok(())
}
