//! `axle_loads.csv`: the total (static plus dynamic) load of every axle of
//! every vehicle of a pass, N, against time, s.
//!
//! Columns: `time_s`, then `<vehicle>_axle<k>_n` (k = 1 the front axle).
//! The time is written with 6 decimals, the loads with 3: every writer of
//! the file goes through [`AxleLoads::write`], so the in-process run,
//! `roadvib axle-loads` and the co-simulation write the same text for the
//! same numbers. A vehicle process writes its own part,
//! `axle_loads.<vehicle>.csv` (the same columns for its axles alone), which
//! the orchestrator joins into the pass's file ([`join_vehicle_parts`]).

use std::path::{Path, PathBuf};
use thiserror::Error;

/// The pass's file name.
pub const FILE: &str = "axle_loads.csv";

/// The file name of one vehicle's part, joined into [`FILE`].
pub fn part_file(vehicle: &str) -> String {
    format!("axle_loads.{vehicle}.csv")
}

/// One column: the load history of one axle of one vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct AxleColumn {
    /// Vehicle name.
    pub vehicle: String,
    /// Axle number, 1 = front.
    pub axle: usize,
    /// Total axle load at each time, N.
    pub load_n: Vec<f64>,
}

impl AxleColumn {
    /// The column's header, `<vehicle>_axle<k>_n`.
    pub fn header(&self) -> String {
        format!("{}_axle{}_n", self.vehicle, self.axle)
    }
}

/// The contents of an `axle_loads.csv` (or of one vehicle's part).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AxleLoads {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// One column per axle, vehicle by vehicle, front axle first.
    pub columns: Vec<AxleColumn>,
}

/// Why an axle-load file could not be written.
#[derive(Debug, Error)]
pub enum WriteAxleLoadsError {
    /// A column has not one value per time.
    #[error("{}: column {column} has {rows} values for {times} times", path.display())]
    Rows {
        /// The file.
        path: PathBuf,
        /// The column's header.
        column: String,
        /// Its values.
        rows: usize,
        /// Times of the file.
        times: usize,
    },
    /// The file system or the CSV writer failed.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
}

/// Why an axle-load file could not be read.
#[derive(Debug, Error)]
pub enum ReadAxleLoadsError {
    /// The file system or the CSV reader failed.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// The header is not `time_s,<vehicle>_axle<k>_n,...`.
    #[error(
        "{}: column {index} is {found:?}, expected {expected}",
        path.display()
    )]
    Header {
        /// The file.
        path: PathBuf,
        /// Column index (0 = time).
        index: usize,
        /// The header found.
        found: String,
        /// What the column should be called.
        expected: &'static str,
    },
    /// A value is not a number.
    #[error("{}: line {line}, column {column}: {text:?} is not a number", path.display())]
    Value {
        /// The file.
        path: PathBuf,
        /// Line of the file (1 = the header).
        line: usize,
        /// The column's header.
        column: String,
        /// The text found.
        text: String,
    },
}

/// Why vehicles' axle loads could not be joined into one file.
#[derive(Debug, Error)]
pub enum JoinAxleLoadsError {
    /// A part could not be read.
    #[error(transparent)]
    Read(#[from] ReadAxleLoadsError),
    /// Two parts have different times.
    #[error(
        "{}: {rows} times, but the vehicles before it have {expected} (the vehicles of a pass share its windows)",
        path.display()
    )]
    Times {
        /// The part.
        path: PathBuf,
        /// Its number of times.
        rows: usize,
        /// The others'.
        expected: usize,
    },
    /// The joined file could not be written.
    #[error(transparent)]
    Write(#[from] WriteAxleLoadsError),
    /// A part could not be removed after it was joined.
    #[error("{}: {source}", path.display())]
    Remove {
        /// The part.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl AxleLoads {
    /// Writes the file `path`.
    pub fn write(&self, path: &Path) -> Result<(), WriteAxleLoadsError> {
        let times = self.time_s.len();
        if let Some(c) = self.columns.iter().find(|c| c.load_n.len() != times) {
            return Err(WriteAxleLoadsError::Rows {
                path: path.to_path_buf(),
                column: c.header(),
                rows: c.load_n.len(),
                times,
            });
        }
        let fail = |source| WriteAxleLoadsError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut w = csv::Writer::from_path(path).map_err(fail)?;
        let mut row = Vec::with_capacity(1 + self.columns.len());
        row.push("time_s".to_string());
        row.extend(self.columns.iter().map(AxleColumn::header));
        w.write_record(&row).map_err(fail)?;
        for (i, t) in self.time_s.iter().enumerate() {
            row.clear();
            row.push(format!("{t:.6}"));
            row.extend(self.columns.iter().map(|c| format!("{:.3}", c.load_n[i])));
            w.write_record(&row).map_err(fail)?;
        }
        w.flush().map_err(|e| fail(e.into()))
    }

    /// Reads the file `path`.
    pub fn read(path: &Path) -> Result<AxleLoads, ReadAxleLoadsError> {
        let fail = |source| ReadAxleLoadsError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let (mut r, header) = super::open_csv(path).map_err(fail)?;
        let bad_header = |index: usize, expected| ReadAxleLoadsError::Header {
            path: path.to_path_buf(),
            index,
            found: header.get(index).cloned().unwrap_or_default(),
            expected,
        };
        if header.first().map(String::as_str) != Some("time_s") {
            return Err(bad_header(0, "time_s"));
        }
        let mut loads = AxleLoads::default();
        for (index, h) in header.iter().enumerate().skip(1) {
            let (vehicle, axle) =
                parse_header(h).ok_or_else(|| bad_header(index, "<vehicle>_axle<k>_n"))?;
            loads.columns.push(AxleColumn {
                vehicle: vehicle.to_string(),
                axle,
                load_n: Vec::new(),
            });
        }
        for (k, rec) in r.records().enumerate() {
            let rec = rec.map_err(fail)?;
            let value = |c: usize| {
                let text = rec.get(c).unwrap_or("");
                text.trim()
                    .parse::<f64>()
                    .map_err(|_| ReadAxleLoadsError::Value {
                        path: path.to_path_buf(),
                        line: k + 2,
                        column: header[c].clone(),
                        text: text.to_string(),
                    })
            };
            loads.time_s.push(value(0)?);
            for (c, col) in loads.columns.iter_mut().enumerate() {
                col.load_n.push(value(c + 1)?);
            }
        }
        Ok(loads)
    }

    /// Appends the columns of `part` (read from `path`), which must have
    /// as many times; the first part gives the times.
    fn append(&mut self, part: AxleLoads, path: &Path) -> Result<(), JoinAxleLoadsError> {
        if self.columns.is_empty() && self.time_s.is_empty() {
            *self = part;
            return Ok(());
        }
        if part.time_s.len() != self.time_s.len() {
            return Err(JoinAxleLoadsError::Times {
                path: path.to_path_buf(),
                rows: part.time_s.len(),
                expected: self.time_s.len(),
            });
        }
        self.columns.extend(part.columns);
        Ok(())
    }
}

/// `<vehicle>_axle<k>_n` as (vehicle, k).
fn parse_header(h: &str) -> Option<(&str, usize)> {
    let (vehicle, k) = h.strip_suffix("_n")?.rsplit_once("_axle")?;
    Some((vehicle, k.parse().ok()?))
}

/// Joins the parts `axle_loads.<vehicle>.csv` in `dir` of `vehicles` (name,
/// and whether the vehicle may have written none: an external program need
/// not) into `dir/axle_loads.csv`, in that order, and removes the parts.
/// Writes nothing and returns false when no vehicle wrote its part.
pub fn join_vehicle_parts(
    dir: &Path,
    vehicles: &[(String, bool)],
) -> Result<bool, JoinAxleLoadsError> {
    let mut joined = AxleLoads::default();
    let mut any = false;
    for (name, optional) in vehicles {
        let part = dir.join(part_file(name));
        if *optional && !part.exists() {
            continue;
        }
        joined.append(AxleLoads::read(&part)?, &part)?;
        any = true;
        std::fs::remove_file(&part).map_err(|source| JoinAxleLoadsError::Remove {
            path: part.clone(),
            source,
        })?;
    }
    if any {
        joined.write(&dir.join(FILE))?;
    }
    Ok(any)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("roadvib-axle-loads-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn vehicle(name: &str, axles: usize, offset_n: f64) -> AxleLoads {
        let time_s: Vec<f64> = (0..5).map(|i| i as f64 * 0.0005).collect();
        AxleLoads {
            columns: (1..=axles)
                .map(|axle| AxleColumn {
                    vehicle: name.into(),
                    axle,
                    load_n: time_s
                        .iter()
                        .map(|t| offset_n * axle as f64 + 1e3 * t - 0.0004)
                        .collect(),
                })
                .collect(),
            time_s,
        }
    }

    #[test]
    fn the_file_has_the_documented_columns_and_digits() {
        let d = dir("digits");
        let path = d.join(FILE);
        vehicle("my_truck", 2, 29_000.123_4).write(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next(),
            Some("time_s,my_truck_axle1_n,my_truck_axle2_n")
        );
        assert_eq!(lines.next(), Some("0.000000,29000.123,58000.246"));
        assert_eq!(lines.next(), Some("0.000500,29000.623,58000.746"));
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn joining_parts_gives_the_file_of_all_vehicles_written_at_once() {
        let d = dir("join");
        let (truck, car) = (vehicle("truck", 2, 30_000.0), vehicle("car", 2, 4_000.0));
        truck.write(&d.join(part_file("truck"))).unwrap();
        car.write(&d.join(part_file("car"))).unwrap();
        let names = [
            ("truck".to_string(), false),
            ("python".to_string(), true),
            ("car".to_string(), false),
        ];
        assert!(join_vehicle_parts(&d, &names).unwrap());
        let mut all = truck.clone();
        all.columns.extend(car.columns.clone());
        all.write(&d.join("at_once.csv")).unwrap();
        assert_eq!(
            std::fs::read(d.join(FILE)).unwrap(),
            std::fs::read(d.join("at_once.csv")).unwrap()
        );
        assert!(!d.join(part_file("truck")).exists(), "parts are removed");
        // Read back: the numbers as written.
        let back = AxleLoads::read(&d.join(FILE)).unwrap();
        assert_eq!(back.columns.len(), 4);
        assert_eq!(
            (back.columns[2].vehicle.as_str(), back.columns[2].axle),
            ("car", 1)
        );
        assert_eq!(back.time_s, all.time_s);
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn no_part_no_file_and_a_missing_required_part_is_an_error() {
        let d = dir("none");
        assert!(!join_vehicle_parts(&d, &[("ext".to_string(), true)]).unwrap());
        assert!(!d.join(FILE).exists());
        let e = join_vehicle_parts(&d, &[("truck".to_string(), false)]).unwrap_err();
        assert!(e.to_string().contains("axle_loads.truck.csv"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn parts_of_different_lengths_and_bad_headers_are_refused() {
        let d = dir("bad");
        vehicle("a", 1, 1.0).write(&d.join(part_file("a"))).unwrap();
        let mut short = vehicle("b", 1, 1.0);
        short.time_s.pop();
        short.columns[0].load_n.pop();
        short.write(&d.join(part_file("b"))).unwrap();
        let names = [("a".to_string(), false), ("b".to_string(), false)];
        let e = join_vehicle_parts(&d, &names).unwrap_err().to_string();
        assert!(
            e.contains("4 times, but the vehicles before it have 5"),
            "{e}"
        );
        std::fs::write(d.join("h.csv"), "time_s,front\n0,1\n").unwrap();
        let e = AxleLoads::read(&d.join("h.csv")).unwrap_err().to_string();
        assert!(e.contains("column 1 is \"front\""), "{e}");
        std::fs::write(d.join("v.csv"), "time_s,a_axle1_n\n0,x\n").unwrap();
        let e = AxleLoads::read(&d.join("v.csv")).unwrap_err().to_string();
        assert!(e.contains("line 2, column a_axle1_n"), "{e}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
