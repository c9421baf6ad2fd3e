//! The grid blocks of a model, top down: where each starts, its spacing,
//! and its [`Geometry`].
//!
//! Every block spans the whole lateral domain. Block b has spacing
//! h_b = R_b h (R_b the product of the factors down to it) and shares the
//! lateral node lines of the blocks above: the top block's node counts are
//! rounded up so that (nx - 1) and (ny - 1) (nx and ny when periodic) are
//! multiples of the total factor R, and the absorbing layers keep the same
//! thickness in metres in every block (their cell count divided by R_b), so
//! the CPML profile d(x) is the same function of position everywhere.
//! Consecutive blocks overlap in one plane of normal-stress nodes, the
//! interface depth: it is the last row of the block above and row 0 of the
//! block below ([`super::interface`]).

use crate::BuildError;
use crate::model::{Geometry, GroundProfile};
use crate::spec::{BlockSpec, GridKind, SoilSpec, SpecError};

/// Smallest absorbing layer a coarse block may have (cells).
const MIN_PML_CELLS: usize = 4;

/// The deeper blocks of a spec (empty for the uniform grid), validated.
pub(crate) fn block_specs(
    spec: &SoilSpec,
    ground: &GroundProfile,
) -> Result<Vec<BlockSpec>, BuildError> {
    let blocks = match spec.grid.kind {
        GridKind::Uniform => {
            if !spec.grid.blocks.is_empty() {
                return Err(SpecError::new(
                    "soil.grid.block",
                    format!("{} blocks", spec.grid.blocks.len()),
                    "only with soil.grid.kind = \"blocks\"",
                )
                .into());
            }
            vec![]
        }
        GridKind::Blocks => {
            if spec.grid.blocks.is_empty() {
                return Err(SpecError::new(
                    "soil.grid.block",
                    "[]",
                    "kind = \"blocks\" needs at least one [[soil.grid.block]]",
                )
                .into());
            }
            spec.grid.blocks.clone()
        }
        GridKind::Auto => auto_blocks(spec, ground),
    };
    validate(spec, ground, &blocks)?;
    Ok(blocks)
}

/// Rows of the block above an interface that the restriction to the block
/// below reads: 2 coarse cells (factor r) plus half a fine cell (for
/// factor 2 also the filtered row's 8 points around the ghost row next to
/// the interface, 4.5 fine cells above it).
fn rows_above(factor: usize) -> usize {
    2 * factor + 1
}

/// The shallowest depth (m) at which a block of spacing `hb` may start:
/// every layer from there down keeps `target` points per shear wavelength
/// at `f_max`, with two cells of the block (its top ghost rows) inside one
/// layer, below the pavement. Why one layer: with a layer boundary between
/// the block's ghost rows and its top, the interface is unstable even with
/// its filtered restriction (the coarse validation case, h = 0.5 m for
/// 20 Hz, with the coarse block from 3.0 m and layer 4 from 2.5 m, blew up
/// after 0.5 s; from 4.5 m it runs through).
fn coarsest_start(spec: &SoilSpec, ground: &GroundProfile, hb: f64, target: f64) -> Option<f64> {
    let ok = |z: f64| {
        ground
            .within(z, f64::INFINITY)
            .all(|m| m.vs / (spec.f_max_hz * hb) >= target)
    };
    let tops: Vec<f64> = ground
        .subgrade
        .iter()
        .map(|(t, _)| *t)
        .filter(|&t| t >= ground.pavement_depth)
        .chain(std::iter::once(ground.pavement_depth))
        .collect();
    let one_layer = |t: f64| {
        !tops
            .iter()
            .any(|&u| u > t + 1e-9 && u <= t + 2.0 * hb + 1e-9)
    };
    tops.iter()
        .copied()
        .filter(|&t| ok(t) && one_layer(t))
        .map(|t| t + 2.0 * hb)
        .reduce(f64::min)
}

/// Warnings about the block interfaces of `geos` (top block first) in
/// the layout that has been seen to grow without bound: a layer's top (or
/// the pavement's bottom) between a block's first ghost row (one of its
/// cells above its top) and its top. Both blow-ups met so far were so
/// (the coarse validation case with a block from 3.0 m of 1 m cells and
/// layer 4 from 2.5 m; an explicit block at 3.0 m under `quick.toml`'s
/// layers, 0.85 s into a pass). Each warning names the key
/// (`soil.grid.block[i].top_m` for explicit blocks) and the depth the
/// automatic blocks would keep, two of the block's cells below the layer's
/// top ([`coarsest_start`]), on the rows of the block above.
pub(crate) fn interface_warnings(
    spec: &SoilSpec,
    ground: &GroundProfile,
    geos: &[Geometry],
) -> Vec<String> {
    let name = |i: usize| {
        spec.layers
            .get(i)
            .and_then(|l| l.name.clone())
            .unwrap_or_else(|| format!("layer {}", i + 1))
    };
    let mut tops: Vec<(f64, String)> = ground
        .subgrade
        .iter()
        .enumerate()
        .filter(|(_, (t, _))| *t > 0.0)
        .map(|(i, (t, _))| (*t, format!("layer '{}' begins", name(i))))
        .collect();
    if ground.pavement_depth > 0.0 {
        tops.push((ground.pavement_depth, "the pavement ends".into()));
    }
    let explicit = spec.grid.kind == GridKind::Blocks;
    let mut out = vec![];
    for (b, w) in geos.windows(2).enumerate() {
        let (above, g) = (&w[0], &w[1]);
        let (z, hb) = (g.z0, g.h);
        let tol = 1e-9 * hb;
        for (u, what) in &tops {
            if !(*u > z - hb + tol && *u < z - tol) {
                continue;
            }
            // the first row of the block above two of this block's cells
            // below the layer's top
            let rows = ((u + 2.0 * hb - above.z0) / above.h - 1e-9).ceil();
            let safe = above.z0 + rows * above.h;
            let key = if explicit {
                format!("soil.grid.block[{b}].top_m = {z} m")
            } else {
                format!("the grid block from {z} m")
            };
            out.push(format!(
                "{key}: {what} at {u} m, between the block's first ghost row ({} m) and its top; \
                 block interfaces so placed have been seen to grow without bound (the automatic \
                 blocks keep both ghost rows, two of the block's cells of {hb} m, below a layer's \
                 top: top_m >= {safe} m)",
                z - hb
            ));
        }
    }
    out
}

/// Points per shear wavelength that the deeper blocks of `kind = "auto"`
/// keep at least, where the top block has more: the lower end of what
/// physics.md asks for the Rayleigh waves (10-15), which carry most of the
/// energy near the surface and decay with depth.
const AUTO_BLOCK_PPW: f64 = 10.0;

/// The blocks `kind = "auto"` chooses: top down, a block twice as coarse
/// as the one above wherever every layer below keeps the top block's
/// points per shear wavelength, or [`AUTO_BLOCK_PPW`] where the top block
/// has more (and at least the scheme's minimum), while the absorbing
/// layers stay at least 6 cells thick in every block and each block keeps
/// at least 4 of its own rows above the physical bottom.
pub(crate) fn auto_blocks(spec: &SoilSpec, ground: &GroundProfile) -> Vec<BlockSpec> {
    let required = if spec.order == 2 { 12.0 } else { 8.0 };
    let target = ground
        .all()
        .map(|m| m.vs / (spec.f_max_hz * spec.h_m))
        .fold(f64::INFINITY, f64::min)
        .min(AUTO_BLOCK_PPW)
        .max(required);
    let mut out = vec![];
    let (mut hb, mut top, mut r) = (spec.h_m, 0.0f64, 1usize);
    loop {
        let r2 = 2 * r;
        if !spec.pml_cells.is_multiple_of(r2) || spec.pml_cells / r2 < 6 {
            break;
        }
        let Some(start) = coarsest_start(spec, ground, 2.0 * hb, target) else {
            break;
        };
        let min_top = top + rows_above(2) as f64 * hb;
        // the interface on a row of the block above
        let z = top + ((start.max(min_top) - top) / hb - 1e-9).ceil() * hb;
        if z + 4.0 * 2.0 * hb > spec.depth_m {
            break;
        }
        out.push(BlockSpec {
            top_m: z,
            factor: 2,
        });
        (hb, top, r) = (2.0 * hb, z, r2);
    }
    out
}

fn validate(
    spec: &SoilSpec,
    ground: &GroundProfile,
    blocks: &[BlockSpec],
) -> Result<(), SpecError> {
    let (mut hb, mut top, mut r) = (spec.h_m, 0.0f64, 1usize);
    let geo = Geometry::from_spec(spec);
    for (i, b) in blocks.iter().enumerate() {
        let key = |k: &str| format!("soil.grid.block[{i}].{k}");
        if !(b.factor == 2 || b.factor == 3) {
            return Err(SpecError::new(key("factor"), b.factor, "must be 2 or 3"));
        }
        let h_new = hb * b.factor as f64;
        let min_top = top + rows_above(b.factor) as f64 * hb;
        let rows = (b.top_m - top) / hb;
        if !(b.top_m.is_finite() && b.top_m >= min_top - 1e-9 * hb) {
            return Err(SpecError::new(
                key("top_m"),
                b.top_m,
                format!(
                    "must be at least {min_top} m ({} rows of {hb} m below the block above, at {top} m)",
                    rows_above(b.factor)
                ),
            ));
        }
        if (rows - rows.round()).abs() > 1e-6 {
            return Err(SpecError::new(
                key("top_m"),
                b.top_m,
                format!("must be {top} m plus a multiple of the spacing above, {hb} m"),
            ));
        }
        if b.top_m + 4.0 * h_new > spec.depth_m + 1e-9 {
            return Err(SpecError::new(
                key("top_m"),
                b.top_m,
                format!(
                    "must leave at least 4 cells of {h_new} m above soil.depth_m = {} m",
                    spec.depth_m
                ),
            ));
        }
        if b.top_m - 2.0 * h_new < ground.pavement_depth - 1e-9 {
            return Err(SpecError::new(
                key("top_m"),
                b.top_m,
                format!(
                    "must be at least 2 cells ({} m) below the pavement ({} m deep)",
                    2.0 * h_new,
                    ground.pavement_depth
                ),
            ));
        }
        r *= b.factor;
        for (name, cells) in [
            ("lateral", geo.pml_xhi.max(geo.pml_ylo)),
            ("bottom", geo.pml_z),
        ] {
            if cells > 0 && (!cells.is_multiple_of(r) || cells / r < MIN_PML_CELLS) {
                return Err(SpecError::new(
                    "soil.pml_cells",
                    spec.pml_cells,
                    format!(
                        "the {name} absorbing layer must be a multiple of the blocks' total factor {r} \
                         and leave at least {MIN_PML_CELLS} cells in the coarsest block"
                    ),
                ));
            }
        }
        (hb, top) = (h_new, b.top_m);
    }
    Ok(())
}

/// The geometries of the blocks, top down (one for the uniform grid).
pub(crate) fn geometries(spec: &SoilSpec, blocks: &[BlockSpec]) -> Vec<Geometry> {
    if blocks.is_empty() {
        return vec![Geometry::from_spec(spec)];
    }
    let h = spec.h_m;
    let total: usize = blocks.iter().map(|b| b.factor).product();
    let round = |len: f64| {
        let n = ((len / h) - 1e-9).ceil().max(1.0) as usize;
        n.div_ceil(total) * total
    };
    let mut s = spec.clone();
    s.x_extent_m = round(spec.x_extent_m) as f64 * h;
    s.y_max_m = spec.y_min_m + round(spec.y_max_m - spec.y_min_m) as f64 * h;
    let full = Geometry::from_spec(&s);
    let mut top = full.clone();
    top.nz = ((blocks[0].top_m / h).round() as usize) + 1;
    top.pml_z = 0;
    top.rigid_bottom = false;
    top.dashpot_bottom = false;
    let mut out = vec![top];
    let mut r = 1;
    for (b, bs) in blocks.iter().enumerate() {
        r *= bs.factor;
        let hb = h * r as f64;
        let lat = |n: usize, periodic: bool| {
            if periodic { n / r } else { (n - 1) / r + 1 }
        };
        let mut g = full.clone();
        g.h = hb;
        g.z0 = bs.top_m;
        g.free_surface = false;
        g.nx = lat(full.nx, full.periodic_x);
        g.ny = lat(full.ny, full.periodic_y);
        g.pml_xlo = full.pml_xlo / r;
        g.pml_xhi = full.pml_xhi / r;
        g.pml_ylo = full.pml_ylo / r;
        g.pml_yhi = full.pml_yhi / r;
        match blocks.get(b + 1) {
            Some(next) => {
                g.nz = ((next.top_m - bs.top_m) / hb).round() as usize + 1;
                g.pml_z = 0;
                g.rigid_bottom = false;
                g.dashpot_bottom = false;
            }
            None => {
                g.pml_z = full.pml_z / r;
                g.nz = (((spec.depth_m - bs.top_m) / hb) - 1e-9).ceil().max(1.0) as usize
                    + 1
                    + g.pml_z;
            }
        }
        out.push(g);
    }
    out
}
