//! Maps of a field on the lattice's cells as PNG: the front face, the mid-depth section and the rear
//! face of the block, the x-z section through the centre below, in mm on equal axes, with a titled
//! colour bar (the colour scale is `plot::colour`).

use super::plot::{self, MapPanel};
use crate::scene::Lattice;
use anyhow::Result;
use std::path::Path;

/// Picture size (pixels): three face maps side by side over the section.
pub const SIZE: (u32, u32) = (1500, 760);

/// Writes `path` (atomically): `values` (one per cell, lattice order) as the four maps, coloured
/// linearly over `range` (low, high), under `title`, with the colour bar labelled `bar`.
pub fn write_field_maps(
    path: &Path,
    lattice: &Lattice,
    values: &[f64],
    range: (f64, f64),
    title: &str,
    bar: &str,
) -> Result<()> {
    let [nx, ny, nz] = lattice.counts;
    let span = if range.1 > range.0 { range.1 - range.0 } else { 1.0 };
    let at = move |c: [usize; 3]| (values[lattice.index(c)] - range.0) / span;
    let mm = |a: usize| 1e3 * lattice.origin[a];
    let cell = 1e3 * lattice.spacing;
    let face = |name: &str, iz: usize| MapPanel {
        caption: format!("{name} (layer {} of {nz} from the front)", nz - iz),
        axes: ("x (mm)", "y (mm)"),
        origin: (mm(0), mm(1)),
        cell,
        counts: (nx, ny),
        value: Box::new(move |ix, iy| at([ix, iy, iz])),
    };
    let section = MapPanel {
        caption: format!(
            "x-z section through the centre (y = {:.0} mm), the struck face on top",
            mm(1) + cell * (ny / 2) as f64 + 0.5 * cell
        ),
        axes: ("x (mm)", "z (mm)"),
        origin: (mm(0), mm(2)),
        cell,
        counts: (nx, nz),
        value: Box::new(move |ix, iz| at([ix, ny / 2, iz])),
    };
    let rows = [
        (
            "faces, as seen from the front".to_string(),
            vec![face("front face", nz - 1), face("mid-depth section", nz / 2), face("rear face", 0)],
        ),
        ("section".to_string(), vec![section]),
    ];
    crate::store::atomic::write_atomically_with(path, |tmp| plot::map_rows(tmp, SIZE, title, &rows, range, bar))
}
