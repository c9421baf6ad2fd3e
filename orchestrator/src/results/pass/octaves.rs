//! `third_octaves.csv`: one-third-octave band levels of every receiver.

use super::*;

/// Each receiver's vz levels (dB) per band, labelled for the plot.
pub(super) type VzLevels = Vec<(String, Vec<f64>)>;

/// `third_octaves.csv`, and the vz levels for the plot.
pub(super) fn third_octaves(
    receivers: &[ReceiverPpv],
    rec: &Receivers,
) -> Result<(String, VzLevels), ResultsError> {
    let mut oct = format!(
        "# {BAND_DESCRIPTION}; band_hz = exact centre frequency\nreceiver,component,band_hz,rms_mm_s,level_db_re_1e-9_m_s\n"
    );
    let mut vz_levels: VzLevels = Vec::new();
    for r in receivers {
        for c in COMPONENTS {
            let Some(col) = rec.component(&r.name, c) else {
                continue;
            };
            let ms: Vec<f64> = col.iter().map(|v| v / MM_PER_M).collect();
            let levels = analysis::third_octave_levels(&ms, rec.dt_s).map_err(|e| {
                ResultsError::analysis(&rec.path, format!("{}_v{c}_mm_s", r.name), e)
            })?;
            for l in &levels {
                let _ = writeln!(
                    oct,
                    "{},{c},{},{},{}",
                    r.name,
                    f(l.band.centre_hz),
                    f(l.rms_mm_s),
                    f(l.level_db)
                );
            }
            if c == "z" {
                vz_levels.push((
                    format!("{} vz", r.name),
                    levels.iter().map(|l| l.level_db).collect(),
                ));
            }
        }
    }
    Ok((oct, vz_levels))
}
