//! Maps of a per-particle field as PNG: the front face, the mid-depth section and the rear face of
//! the block side by side, the x-z section through the centre below, and a colour bar (the low end of
//! the range at the bottom) on the right. Each particle is a square of pixels; x runs right, y up (z
//! up in the section).

use crate::scene::Lattice;
use std::io::BufWriter;
use std::path::Path;

/// Pixels per particle edge.
const CELL: usize = 4;
/// Gap between panels (pixels).
const GAP: usize = 12;
const BACKGROUND: [u8; 3] = [255, 255, 255];

/// A perceptually ordered map from 0 (dark blue) through purple and orange to 1 (light yellow),
/// close to matplotlib's "inferno" at five anchors.
pub fn colour(value: f64) -> [u8; 3] {
    const ANCHORS: [[f64; 3]; 5] =
        [[0.0, 0.0, 4.0], [87.0, 16.0, 110.0], [188.0, 55.0, 84.0], [249.0, 142.0, 9.0], [252.0, 255.0, 164.0]];
    let t = value.clamp(0.0, 1.0) * (ANCHORS.len() - 1) as f64;
    let k = (t.floor() as usize).min(ANCHORS.len() - 2);
    let f = t - k as f64;
    [0, 1, 2].map(|c| (ANCHORS[k][c] + f * (ANCHORS[k + 1][c] - ANCHORS[k][c])).round() as u8)
}

struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl Canvas {
    fn new(width: usize, height: usize) -> Canvas {
        Canvas { width, height, pixels: BACKGROUND.repeat(width * height) }
    }

    fn fill(&mut self, x0: usize, y0: usize, w: usize, h: usize, rgb: [u8; 3]) {
        for y in y0..(y0 + h).min(self.height) {
            for x in x0..(x0 + w).min(self.width) {
                let k = 3 * (y * self.width + x);
                self.pixels[k..k + 3].copy_from_slice(&rgb);
            }
        }
    }

    /// A panel of `cols` x `rows` particles at (x0, y0), `value(col, row)` with row 0 at the bottom.
    fn panel(&mut self, x0: usize, y0: usize, cols: usize, rows: usize, value: impl Fn(usize, usize) -> f64) {
        for row in 0..rows {
            for col in 0..cols {
                let y = y0 + (rows - 1 - row) * CELL;
                self.fill(x0 + col * CELL, y, CELL, CELL, colour(value(col, row)));
            }
        }
    }
}

/// Writes `path`: a field (one value per particle, lattice order) as four maps, coloured linearly
/// over `range` (low, high).
pub fn write_field_maps(path: &Path, lattice: &Lattice, values: &[f64], range: (f64, f64)) -> std::io::Result<()> {
    let [nx, ny, nz] = lattice.counts;
    let span = if range.1 > range.0 { range.1 - range.0 } else { 1.0 };
    let d = |ix: usize, iy: usize, iz: usize| (values[lattice.index([ix, iy, iz])] - range.0) / span;
    let (face_w, face_h) = (nx * CELL, ny * CELL);
    let bar_w = 3 * CELL;
    let width = 3 * face_w + 3 * GAP + bar_w + GAP;
    let height = GAP + face_h + GAP + nz * CELL + GAP;
    let mut canvas = Canvas::new(width, height);
    canvas.panel(GAP, GAP, nx, ny, |ix, iy| d(ix, iy, nz - 1)); // front face (struck, z_max)
    canvas.panel(2 * GAP + face_w, GAP, nx, ny, |ix, iy| d(ix, iy, nz / 2)); // mid-depth
    canvas.panel(3 * GAP + 2 * face_w, GAP, nx, ny, |ix, iy| d(ix, iy, 0)); // rear face
    canvas.panel(GAP, 2 * GAP + face_h, nx, nz, |ix, iz| d(ix, ny / 2, iz)); // x-z section
    let bar_x = 3 * face_w + 4 * GAP;
    for y in 0..face_h {
        canvas.fill(bar_x, GAP + y, bar_w, 1, colour(1.0 - y as f64 / (face_h - 1).max(1) as f64));
    }
    let file = std::fs::File::create(path)?;
    let mut encoder = png::Encoder::new(BufWriter::new(file), width as u32, height as u32);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer.write_image_data(&canvas.pixels).map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}
