//! Legacy VTK files (`STRUCTURED_POINTS`) of ground velocity fields, readable
//! by ParaView and VisIt.
//!
//! The legacy format is chosen over XML because it needs no library and no
//! base64 or compression code; files with numbered names
//! (`surface_vz_000.vtk`, `surface_vz_001.vtk`, ...) open in ParaView as one
//! time series. Coordinates are the physics axes (x across the road, y
//! along it, z up, m), so the surface is the plane z = 0 and the ground is
//! below it.

use std::io::Write;
use std::path::Path;

/// Writes a 2D scalar field on the uniform surface grid `x_m` by `y_m`
/// (values row-major `[iy * nx + ix]`, in the unit the name states) as an
/// ASCII structured-points file at z = 0. The grid must be uniform: its
/// spacing is taken from the first two points of each axis.
pub fn write_surface_scalar(
    path: &Path,
    title: &str,
    x_m: &[f64],
    y_m: &[f64],
    name: &str,
    values: &[f64],
) -> std::io::Result<()> {
    let (nx, ny) = surface_grid(path, x_m, y_m, values)?;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    header(
        &mut w,
        title,
        "ASCII",
        [nx, ny, 1],
        [x_m[0], y_m[0], 0.0],
        [spacing(x_m), spacing(y_m), 1.0],
    )?;
    writeln!(w, "SCALARS {name} float 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    for row in values.chunks(nx) {
        let line: Vec<String> = row.iter().map(|v| format!("{:.6e}", *v as f32)).collect();
        writeln!(w, "{}", line.join(" "))?;
    }
    w.flush()
}

/// The legacy header of a structured-points data set with `dims` points
/// from `origin` (m) at `spacing` (m), up to its `POINT_DATA` line.
fn header(
    w: &mut impl Write,
    title: &str,
    encoding: &str,
    dims: [usize; 3],
    origin: [f64; 3],
    spacing: [f64; 3],
) -> std::io::Result<()> {
    let [nx, ny, nz] = dims;
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "{}", one_line(title))?;
    writeln!(w, "{encoding}")?;
    writeln!(w, "DATASET STRUCTURED_POINTS")?;
    writeln!(w, "DIMENSIONS {nx} {ny} {nz}")?;
    writeln!(w, "ORIGIN {} {} {}", origin[0], origin[1], origin[2])?;
    writeln!(w, "SPACING {} {} {}", spacing[0], spacing[1], spacing[2])?;
    writeln!(w, "POINT_DATA {}", nx * ny * nz)
}

/// Writes the velocity of the physical volume (mm/s vectors named
/// `velocity_mm_s`, plus the vertical component `vz_mm_s`) as a binary
/// structured-points file (big-endian float32, as the legacy format
/// requires).
pub fn write_volume_velocity(
    path: &Path,
    title: &str,
    field: &soil::VolumeField,
) -> std::io::Result<()> {
    let (nx, ny, nz) = (field.nx, field.ny, field.nz);
    let n = nx * ny * nz;
    if n != field.v_m_s.len() || n == 0 {
        return Err(std::io::Error::other(format!(
            "{}: {nx} x {ny} x {nz} grid but {} values",
            path.display(),
            field.v_m_s.len()
        )));
    }
    let h = field.h_m;
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    header(
        &mut w,
        title,
        "BINARY",
        [nx, ny, nz],
        [field.x0_m, field.y0_m, -((nz - 1) as f64) * h],
        [h; 3],
    )?;
    writeln!(w, "VECTORS velocity_mm_s float")?;
    for v in &field.v_m_s {
        for c in v {
            w.write_all(&(c * 1e3).to_be_bytes())?;
        }
    }
    writeln!(w)?;
    writeln!(w, "SCALARS vz_mm_s float 1")?;
    writeln!(w, "LOOKUP_TABLE default")?;
    for v in &field.v_m_s {
        w.write_all(&(v[2] * 1e3).to_be_bytes())?;
    }
    writeln!(w)?;
    w.flush()
}

/// Writes the same 2D scalar field as [`write_surface_scalar`] as a VTK XML
/// image-data file (`.vti`, ASCII data) at z = 0, with the snapshot time
/// `time_s` (s) as the `TimeValue` field array. Why both formats: a ParaView
/// collection (`.pvd`) can list XML files only, and the XML readers of VTK
/// 8.2 and later take `TimeValue` as the data set's time; the legacy files
/// stay for the readers that know only them.
pub fn write_surface_scalar_xml(
    path: &Path,
    x_m: &[f64],
    y_m: &[f64],
    name: &str,
    values: &[f64],
    time_s: f64,
) -> std::io::Result<()> {
    let (nx, ny) = surface_grid(path, x_m, y_m, values)?;
    let extent = format!("0 {} 0 {} 0 0", nx - 1, ny - 1);
    let name = xml_attr(name);
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(
        w,
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"{} {} 0\" Spacing=\"{} {} 1\">",
        x_m[0],
        y_m[0],
        spacing(x_m),
        spacing(y_m)
    )?;
    writeln!(w, "    <FieldData>")?;
    writeln!(
        w,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time_s:?}</DataArray>"
    )?;
    writeln!(w, "    </FieldData>")?;
    writeln!(w, "    <Piece Extent=\"{extent}\">")?;
    writeln!(w, "      <PointData Scalars=\"{name}\">")?;
    writeln!(
        w,
        "        <DataArray type=\"Float32\" Name=\"{name}\" format=\"ascii\">"
    )?;
    for row in values.chunks(nx) {
        let line: Vec<String> = row.iter().map(|v| format!("{:.6e}", *v as f32)).collect();
        writeln!(w, "          {}", line.join(" "))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </PointData>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </ImageData>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()
}

/// Text safe inside an XML attribute value (`&`, `<`, `>` and quotes
/// escaped).
pub fn xml_attr(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// The header's title line: one line of at most 255 characters.
fn one_line(title: &str) -> String {
    title
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .take(255)
        .collect()
}

/// The nodes (nx, ny) of a surface grid of `values` over `x_m` by `y_m`,
/// or an error naming `path` when they do not match.
fn surface_grid(
    path: &Path,
    x_m: &[f64],
    y_m: &[f64],
    values: &[f64],
) -> std::io::Result<(usize, usize)> {
    let (nx, ny) = (x_m.len(), y_m.len());
    if nx * ny != values.len() || nx == 0 || ny == 0 {
        return Err(std::io::Error::other(format!(
            "{}: {nx} x {ny} grid but {} values",
            path.display(),
            values.len()
        )));
    }
    Ok((nx, ny))
}

/// The spacing of the regular coordinates `c` (1 for a single node), m.
fn spacing(c: &[f64]) -> f64 {
    if c.len() > 1 { c[1] - c[0] } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses the ASCII surface file back: the header fields and the values.
    #[test]
    fn surface_file_round_trips() {
        let dir = std::env::temp_dir().join(format!("roadvib-vtk-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("s.vtk");
        let x = [0.125, 0.375, 0.625];
        let y = [-1.0, -0.75];
        let v = [1.0, -2.0, 3.5, 0.0, 1e-3, -7.25];
        write_surface_scalar(&p, "t = 1 s\nsecond line", &x, &y, "vz_mm_s", &v).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "# vtk DataFile Version 3.0");
        assert_eq!(lines[1], "t = 1 s second line");
        assert_eq!(lines[4], "DIMENSIONS 3 2 1");
        assert_eq!(lines[5], "ORIGIN 0.125 -1 0");
        assert_eq!(lines[6], "SPACING 0.25 0.25 1");
        assert_eq!(lines[7], "POINT_DATA 6");
        let back: Vec<f64> = lines[10..]
            .iter()
            .flat_map(|l| l.split_whitespace().map(|t| t.parse::<f64>().unwrap()))
            .collect();
        assert_eq!(back.len(), 6);
        for (a, b) in back.iter().zip(&v) {
            assert!((a - b).abs() <= 1e-6 * b.abs().max(1e-3), "{a} {b}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The binary volume file holds exactly 4 bytes per component after the
    /// headers, big-endian, in mm/s.
    #[test]
    fn volume_file_is_big_endian_mm_s() {
        let dir = std::env::temp_dir().join(format!("roadvib-vtkv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("v.vtk");
        let f = soil::VolumeField {
            time_s: 0.0,
            h_m: 0.5,
            x0_m: 0.25,
            y0_m: -1.0,
            nx: 2,
            ny: 1,
            nz: 2,
            v_m_s: vec![
                [1e-3, 0.0, -2e-3],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 4e-3],
            ],
        };
        write_volume_velocity(&p, "v", &f).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("ORIGIN 0.25 -1 -0.5"));
        let start = text.find("VECTORS velocity_mm_s float\n").unwrap() + 28;
        let word = |k: usize| {
            f32::from_be_bytes(bytes[start + 4 * k..start + 4 * k + 4].try_into().unwrap())
        };
        assert!((word(0) - 1.0).abs() < 1e-6);
        assert!((word(2) + 2.0).abs() < 1e-6);
        assert!((word(11) - 4.0).abs() < 1e-6);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
