//! Time collections of VTK files, so that ParaView shows a series of
//! snapshots at their simulated times instead of their file numbers.
//!
//! Two forms, because ParaView reads each kind of file through another:
//! a `.pvd` collection (XML, `<DataSet timestep="..." file="..."/>`) lists
//! XML data sets only (`.vti`, `.vtu`, ...: VTK's collection reader has no
//! legacy reader), and a `.series` file (JSON, `{"file-series-version":
//! "1.0", "files": [{"name", "time"}]}`, named `<series>.vtk.series`) lists
//! files of any format ParaView reads, legacy `.vtk` included. Times are in
//! s from the start of the pass; file names are relative to the collection.

use std::io::Write;
use std::path::Path;

/// One member of a time collection: its time (s) and its file name,
/// relative to the collection file's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesMember {
    /// Simulated time of the data set, s.
    pub time_s: f64,
    /// File name relative to the collection.
    pub file: String,
}

/// Writes a ParaView `.pvd` collection of `members` (XML data sets only).
pub fn write_pvd(path: &Path, members: &[SeriesMember]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">"
    )?;
    writeln!(w, "  <Collection>")?;
    for m in members {
        // `{:?}` prints the shortest text that parses back to the same f64.
        writeln!(
            w,
            "    <DataSet timestep=\"{:?}\" group=\"\" part=\"0\" file=\"{}\"/>",
            m.time_s,
            crate::io::vtk::xml_attr(&m.file)
        )?;
    }
    writeln!(w, "  </Collection>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()
}

/// Writes a ParaView file-series description (`<series>.vtk.series`) of
/// `members` (any file format ParaView reads).
pub fn write_series(path: &Path, members: &[SeriesMember]) -> std::io::Result<()> {
    let files: Vec<serde_json::Value> = members
        .iter()
        .map(|m| serde_json::json!({"name": m.file, "time": m.time_s}))
        .collect();
    let doc = serde_json::json!({"file-series-version": "1.0", "files": files});
    std::fs::write(path, format!("{doc:#}\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The `.pvd` parses back (attribute by attribute, as an XML reader
    /// would split it) to the members written, times exact.
    #[test]
    fn pvd_lists_every_member_with_its_time() {
        let dir = std::env::temp_dir().join(format!("roadvib-pvd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.pvd");
        let members = vec![
            SeriesMember {
                time_s: 0.1 + 0.2,
                file: "a_000.vti".into(),
            },
            SeriesMember {
                time_s: 1.0 / 3.0,
                file: "b&<\"x\">.vti".into(),
            },
        ];
        write_pvd(&p, &members).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let attr = |tag: &str, key: &str| -> String {
            let start = tag.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
            let end = start + tag[start..].find('"').unwrap();
            tag[start..end]
                .replace("&quot;", "\"")
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&apos;", "'")
                .replace("&amp;", "&")
        };
        let back: Vec<SeriesMember> = text
            .split("<DataSet ")
            .skip(1)
            .map(|tag| SeriesMember {
                time_s: attr(tag, "timestep").parse().unwrap(),
                file: attr(tag, "file"),
            })
            .collect();
        assert_eq!(back, members);
        assert!(text.contains("<VTKFile type=\"Collection\""));
        let s = dir.join("s.vtk.series");
        write_series(&s, &members).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&s).unwrap()).unwrap();
        assert_eq!(v["file-series-version"], "1.0");
        assert_eq!(v["files"][1]["name"], "b&<\"x\">.vti");
        assert_eq!(v["files"][0]["time"].as_f64(), Some(0.1 + 0.2));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
