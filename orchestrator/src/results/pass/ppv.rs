//! `ppv.csv`: every receiver's peaks, their times and dominant frequencies.

use super::*;

/// Peaks, their times and the dominant frequencies of every receiver.
pub(super) fn receiver_peaks(
    rec: &Receivers,
    p: &PassSummary,
) -> Result<Vec<ReceiverPpv>, ResultsError> {
    let (rpath, dt_r, time_r) = (&rec.path, rec.dt_s, rec.time_s());
    let mut receivers = Vec::new();
    for r in &p.receivers {
        let rname = r.name.clone();
        let mut cols: Vec<&[f64]> = Vec::new();
        for c in COMPONENTS {
            cols.push(rec.component(&rname, c).ok_or_else(|| {
                ResultsError::table(rpath, TableProblem::NoColumn(format!("{rname}_v{c}_mm_s")))
            })?);
        }
        let ms: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| c.iter().map(|v| v / MM_PER_M).collect())
            .collect();
        let mut ppv = [0.0; 3];
        let mut tp = [0.0; 3];
        let mut fd = [f64::NAN; 3];
        for k in 0..3 {
            let pk = analysis::peak(&ms[k], dt_r).map_err(|e| {
                ResultsError::analysis(rpath, format!("{rname} v{}", COMPONENTS[k]), e)
            })?;
            ppv[k] = cols[k][pk.index].abs();
            tp[k] = time_r[pk.index];
            fd[k] = analysis::dominant_frequency_hz(cols[k], dt_r).unwrap_or(f64::NAN);
        }
        let pv = analysis::peak_vector_sum(&ms[0], &ms[1], &ms[2], dt_r)
            .map_err(|e| ResultsError::analysis(rpath, rname.clone(), e))?;
        receivers.push(ReceiverPpv {
            name: rname,
            x_m: r.x_m,
            y_m: r.y_m,
            depth_m: r.depth_m,
            ppv_mm_s: ppv,
            t_peak_s: tp,
            vector_mm_s: pv.value_mm_s,
            t_vector_s: time_r[pv.index],
            f_dom_hz: fd,
        });
    }
    Ok(receivers)
}

/// `ppv.csv`: one row per receiver.
pub(super) fn ppv_csv(receivers: &[ReceiverPpv]) -> String {
    let mut csv = String::from(
        "name,x_m,y_m,ppv_x_mm_s,ppv_y_mm_s,ppv_z_mm_s,ppv_vector_mm_s,t_peak_x_s,t_peak_y_s,\
         t_peak_z_s,t_peak_vector_s,f_dom_x_hz,f_dom_y_hz,f_dom_z_hz\n",
    );
    for r in receivers {
        let cells = [r.x_m, r.y_m]
            .into_iter()
            .chain(r.ppv_mm_s)
            .chain([r.vector_mm_s])
            .chain(r.t_peak_s)
            .chain([r.t_vector_s])
            .chain(r.f_dom_hz)
            .map(f);
        let _ = writeln!(csv, "{},{}", r.name, cells.collect::<Vec<_>>().join(","));
    }
    csv
}
