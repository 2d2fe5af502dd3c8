//! Particle-particle contact (docs/MODEL.md §4, the role of LAMMPS SMD's `smd/hertz`): debris and
//! crack faces must not pass through the body. Without it a deleted particle flies through intact
//! material as a ghost, and a rod drills a clean tunnel whose only resistance is the inertia of the
//! particles it hits.
//!
//! Two particles touch when their centres are closer than 2r, r the contact radius (half the
//! spacing, as for the projectile), or than their reference distance if that is shorter: a pair that
//! rested closer than 2r must not find itself pressed by a spring the moment its bond breaks (on an
//! irregular lattice that injected energy until the run diverged). A pair held by an intact bond between two active particles
//! interacts through the SPH forces instead. Only "loose" particles (deleted, or with a broken bond)
//! look for partners, so an intact body costs nothing. Linear penalty k_ij = w^2 m_ij, m_ij the
//! reduced mass and w the projectile contact's angular frequency: every touching pair oscillates at
//! w, which the time step already resolves. A dashpot at a fraction zeta of critical damping makes
//! the collisions inelastic, as between concrete fragments (LAMMPS's Hertz contact is elastic); the
//! force never pulls. Optional Coulomb friction mu |F_n| opposes the tangential slip; below the slip
//! speed at which it would exceed the pair's critical viscous damping it is that damping instead
//! (regularised Coulomb: an explicit step cannot integrate a stiffer stick).

use super::tensor::{Vec3, add, dot, scale, sub};
use rayon::prelude::*;

/// The particle-particle penalty contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CollisionLaw {
    /// Contact radius r of a particle (m): a pair touches below 2r.
    pub radius: f64,
    /// Angular frequency w of a touching pair (rad/s): stiffness per reduced mass is w^2.
    pub frequency: f64,
    /// Dashpot as a fraction zeta of critical damping (0 elastic, 1 critical).
    pub damping_ratio: f64,
    /// Coulomb friction coefficient mu (0: frictionless).
    pub friction: f64,
}

/// Bits of a cell key per axis: x in the lowest, then y, then z, so that sorted keys run along x
/// fastest, as the particles of a lattice body are numbered.
const AXIS_BITS: u32 = 21;

/// Cells this far from the origin (in cells, per axis) or further are out of reach: a particle there
/// is kilometres away from the body and touches nothing. A cell in reach and its neighbours, one
/// cell further, then fit an axis of the key.
const CELL_RANGE: i64 = (1 << (AXIS_BITS - 1)) - 1;

/// The key of cell c, each axis offset by CELL_RANGE into AXIS_BITS bits.
fn key(c: [i64; 3]) -> u64 {
    let [x, y, z] = c.map(|v| (v + CELL_RANGE) as u64);
    (z << (2 * AXIS_BITS)) | (y << AXIS_BITS) | x
}

/// A key's y and z cells.
fn row_of(key: u64) -> (i64, i64) {
    let mask = (1 << AXIS_BITS) - 1;
    (((key >> AXIS_BITS) & mask) as i64 - CELL_RANGE, (key >> (2 * AXIS_BITS)) as i64 - CELL_RANGE)
}

/// Finds the touching pairs each step; reuses its buffers.
#[derive(Clone, Debug, Default)]
pub struct Collisions {
    /// (cell key, particle) of the particles near a loose one, sorted.
    cells: Vec<(u64, u32)>,
    /// Where each row of `cells` starts.
    rows: RowIndex,
    /// The touching pairs (a, b), a < b, sorted: the order their forces are summed in.
    pub pairs: Vec<(u32, u32)>,
}

impl CollisionLaw {
    /// The distance below which a pair touches, for reference separation `d0` = X_b - X_a. Lattice
    /// neighbours rest at 2r up to rounding, and keep 2r exactly.
    pub fn touch_distance(&self, d0: Vec3) -> f64 {
        let (rest, reach) = (dot(d0, d0).sqrt(), 2.0 * self.radius);
        if rest < reach * (1.0 - 1e-9) { rest } else { reach }
    }

    /// The force on particle a from b (N) at separation d = x_b - x_a and relative velocity
    /// u = v_b - v_a, touching below `touch` (m): k overlap + c approach speed, c = 2 zeta w m_ab,
    /// along the line of centres and never attractive, plus the friction along the slip of b
    /// relative to a, min(mu |F_n|, 2 w m_ab |slip|); zero when apart.
    pub fn force(&self, d: Vec3, u: Vec3, mass_a: f64, mass_b: f64, touch: f64) -> Vec3 {
        self.force_parts(d, u, mass_a, mass_b, touch).total
    }

    /// `force` with its dashpot and friction parts, which the energy ledger books apart from the
    /// spring's (the spring's part is the rest).
    pub fn force_parts(&self, d: Vec3, u: Vec3, mass_a: f64, mass_b: f64, touch: f64) -> CollisionForce {
        let distance = dot(d, d).sqrt();
        let overlap = touch - distance;
        if overlap <= 0.0 || distance == 0.0 {
            return CollisionForce::default();
        }
        let reduced = mass_a * mass_b / (mass_a + mass_b);
        let approach = -dot(u, d) / distance;
        let spring = self.frequency * reduced * (self.frequency * overlap);
        let push =
            (self.frequency * reduced * (self.frequency * overlap + 2.0 * self.damping_ratio * approach)).max(0.0);
        let normal = scale(-push / distance, d);
        // The dashpot's part of the push: what it adds to the spring, or takes off it down to zero.
        let damping = scale(-(push - spring) / distance, d);
        if self.friction == 0.0 || push == 0.0 {
            return CollisionForce { total: normal, damping, friction: [0.0; 3] };
        }
        let slip = sub(u, scale(dot(u, d) / (distance * distance), d));
        let speed = dot(slip, slip).sqrt();
        if speed == 0.0 {
            return CollisionForce { total: normal, damping, friction: [0.0; 3] };
        }
        let drag = (self.friction * push).min(2.0 * self.frequency * reduced * speed);
        let friction = scale(drag / speed, slip);
        CollisionForce { total: add(normal, friction), damping, friction }
    }
}

/// A touching pair's force on its first particle (N): the total, and its dashpot and friction parts.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CollisionForce {
    pub total: Vec3,
    pub damping: Vec3,
    pub friction: Vec3,
}

impl Collisions {
    /// Collects the touching pairs among `position` that involve a loose particle and are not held
    /// by a bond (`bonded(a, b)`). Deterministic: the result is sorted whatever the thread count.
    pub fn find(
        &mut self,
        law: &CollisionLaw,
        position: &[Vec3],
        loose: &[bool],
        bonded: impl Fn(usize, usize) -> bool + Sync,
    ) {
        self.pairs.clear();
        self.cells.clear();
        let reach = 2.0 * law.radius;
        let cell_of = |x: &Vec3| -> Option<[i64; 3]> {
            let c = x.map(|v| (v / reach).floor());
            c.iter().all(|v| v.abs() < CELL_RANGE as f64).then(|| c.map(|v| v as i64))
        };
        // Bounding box of the loose particles, widened by the reach: nobody else can touch them.
        let mut lower = [f64::INFINITY; 3];
        let mut upper = [f64::NEG_INFINITY; 3];
        let mut any = false;
        for (x, _) in position.iter().zip(loose).filter(|(_, l)| **l) {
            if cell_of(x).is_none() {
                continue;
            }
            any = true;
            for a in 0..3 {
                lower[a] = lower[a].min(x[a] - reach);
                upper[a] = upper[a].max(x[a] + reach);
            }
        }
        if !any {
            return;
        }
        let inside = |x: &Vec3| (0..3).all(|a| x[a] >= lower[a] && x[a] <= upper[a]);
        self.cells.extend(
            position
                .iter()
                .enumerate()
                .filter(|(_, x)| inside(x))
                .filter_map(|(k, x)| cell_of(x).map(|c| (key(c), k as u32))),
        );
        self.cells.sort_unstable();
        self.rows.index(&self.cells);
        let (cells, rows) = (&self.cells, &self.rows);
        let reach_squared = reach * reach;
        self.pairs.par_extend((0..position.len()).into_par_iter().filter(|&a| loose[a]).flat_map_iter(|a| {
            let mut near = Vec::new();
            if let Some([cx, cy, cz]) = cell_of(&position[a]) {
                // The three cells along x of each neighbouring row are one range of it.
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        let row = rows.row(cells, cy + dy, cz + dz);
                        let (first, last) = (key([cx - 1, cy + dy, cz + dz]), key([cx + 1, cy + dy, cz + dz]));
                        let start = row.partition_point(|&(c, _)| c < first);
                        for &(_, b) in row[start..].iter().take_while(|&&(c, _)| c <= last) {
                            let b = b as usize;
                            // A pair of two loose particles is taken from its lower index.
                            if b == a || (loose[b] && b < a) {
                                continue;
                            }
                            let d = sub(position[b], position[a]);
                            if dot(d, d) < reach_squared && !bonded(a, b) {
                                near.push((a.min(b) as u32, a.max(b) as u32));
                            }
                        }
                    }
                }
            }
            near
        }));
        self.pairs.sort_unstable();
    }
}

/// Where each row of cells (one y and z, x ascending) starts among the sorted cells, over the rows
/// that the cells span: a look-up where a binary search of all the cells had taken 40 % of the
/// search's time (perf, the 10 mm paper target).
#[derive(Clone, Debug, Default)]
struct RowIndex {
    /// The lowest y and z cells, and the rows along y and z.
    y0: i64,
    z0: i64,
    ny: i64,
    nz: i64,
    /// Row (y, z)'s cells at `cells[start[r]..start[r + 1]]`, r = (z - z0) ny + (y - y0). Empty
    /// when the rows would far outnumber the cells (debris flown far off), and then a row is found
    /// by binary search.
    start: Vec<u32>,
}

impl RowIndex {
    fn index(&mut self, cells: &[(u64, u32)]) {
        self.start.clear();
        let (Some(&(first, _)), Some(&(last, _))) = (cells.first(), cells.last()) else {
            return;
        };
        let (y0, y1) = cells.iter().fold((i64::MAX, i64::MIN), |(lo, hi), &(k, _)| {
            let y = row_of(k).0;
            (lo.min(y), hi.max(y))
        });
        (self.y0, self.z0, self.ny) = (y0, row_of(first).1, y1 - y0 + 1);
        self.nz = row_of(last).1 - self.z0 + 1;
        // At most 2^42 rows, as the cells lie within CELL_RANGE: compared before any cast.
        let rows = self.ny * self.nz;
        if rows > 4 * cells.len() as i64 + 1024 {
            return;
        }
        let rows = rows as usize;
        self.start.reserve(rows + 1);
        for (k, &(key, _)) in cells.iter().enumerate() {
            // Sorted keys visit the rows in ascending order.
            let (y, z) = row_of(key);
            let r = self.number(y, z);
            self.start.resize(self.start.len().max(r + 1), k as u32);
        }
        self.start.resize(rows + 1, cells.len() as u32);
    }

    /// The cells of row (y, z), or without an index all the cells, which the caller's binary search
    /// narrows to the cells it wants.
    fn row<'c>(&self, cells: &'c [(u64, u32)], y: i64, z: i64) -> &'c [(u64, u32)] {
        if self.start.is_empty() {
            return cells;
        }
        if !(self.y0..self.y0 + self.ny).contains(&y) || !(self.z0..self.z0 + self.nz).contains(&z) {
            return &[];
        }
        let r = self.number(y, z);
        &cells[self.start[r] as usize..self.start[r + 1] as usize]
    }

    /// Row (y, z)'s place in `start`, for a row within the span.
    fn number(&self, y: i64, z: i64) -> usize {
        ((z - self.z0) * self.ny + (y - self.y0)) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: CollisionLaw = CollisionLaw { radius: 0.5, frequency: 2.0, damping_ratio: 0.5, friction: 0.0 };

    #[test]
    fn force_is_a_spring_and_dashpot_on_the_reduced_mass_that_never_pulls() {
        // Overlap 0.25 along +x at masses 1 and 3: reduced mass 0.75, k = 4 * 0.75 = 3, c = 2 * 0.5 * 2
        // * 0.75 = 1.5. At rest 0.75 N; approaching at 0.5 m/s 0.75 + 0.75 N; separating at 1 m/s zero.
        let at = [0.75, 0.0, 0.0];
        assert_eq!(LAW.force(at, [0.0; 3], 1.0, 3.0, 1.0), [-0.75, 0.0, 0.0]);
        assert_eq!(LAW.force(at, [-0.5, 0.3, 0.0], 1.0, 3.0, 1.0), [-1.5, 0.0, 0.0]);
        assert_eq!(LAW.force(at, [1.0, 0.0, 0.0], 1.0, 3.0, 1.0), [0.0; 3]);
        assert_eq!(LAW.force([1.0, 0.0, 0.0], [-5.0, 0.0, 0.0], 1.0, 3.0, 1.0), [0.0; 3]);
    }

    #[test]
    fn friction_opposes_the_slip_with_coulomb_force_or_critical_damping_when_slow() {
        // The pair above at rest: normal 0.75 N. With mu 0.4 and b sliding at 1 m/s along +y the
        // Coulomb drag 0.3 N pulls a along +y; at 0.01 m/s critical damping 2 w m_ab |slip| = 0.03 N
        // is the smaller. Approach does not count as slip, and a separated pair has no friction.
        let law = CollisionLaw { friction: 0.4, ..LAW };
        let at = [0.75, 0.0, 0.0];
        let close = |f: Vec3, g: [f64; 3]| (0..3).all(|k| (f[k] - g[k]).abs() < 1e-12);
        assert!(close(law.force(at, [0.0, 1.0, 0.0], 1.0, 3.0, 1.0), [-0.75, 0.3, 0.0]));
        assert!(close(law.force(at, [0.0, 0.01, 0.0], 1.0, 3.0, 1.0), [-0.75, 0.03, 0.0]));
        assert!(close(law.force(at, [-0.5, 0.0, 0.0], 1.0, 3.0, 1.0), [-1.5, 0.0, 0.0]));
        assert_eq!(law.force([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1.0, 3.0, 1.0), [0.0; 3]);
    }

    #[test]
    fn a_pair_that_rested_closer_than_two_radii_touches_only_below_its_rest_distance() {
        // Rest distance 0.8 < 2r = 1: at rest no force, compressed to 0.7 the overlap is 0.1.
        let touch = LAW.touch_distance([0.0, 0.8, 0.0]);
        assert_eq!(touch, 0.8);
        assert_eq!(LAW.force([0.0, 0.8, 0.0], [0.0; 3], 1.0, 1.0, touch), [0.0; 3]);
        let f = LAW.force([0.0, 0.7, 0.0], [0.0; 3], 1.0, 1.0, touch);
        assert!((f[1] + 4.0 * 0.5 * 0.1).abs() < 1e-12, "{f:?}");
        // Pairs that rested at 2r or further touch at 2r.
        assert_eq!(LAW.touch_distance([1.0, 1.0, 0.0]), 1.0);
    }

    #[test]
    fn finds_each_touching_pair_once_and_skips_bonded_ones() {
        // A row at spacing 0.9 (all touching their next neighbour), particles 0 and 3 loose, the
        // pair (1, 2) bonded and 3 far away from 4 at 1.5.
        let x: Vec<Vec3> = [0.0, 0.9, 1.8, 2.7, 4.2].iter().map(|&v| [v, 0.0, 0.0]).collect();
        let loose = [true, false, false, true, false];
        let mut c = Collisions::default();
        c.find(&LAW, &x, &loose, |a, b| (a.min(b), a.max(b)) == (1, 2));
        assert_eq!(c.pairs, vec![(0, 1), (2, 3)]);
        // Nothing loose: nothing searched.
        c.find(&LAW, &x, &[false; 5], |_, _| false);
        assert!(c.pairs.is_empty());
    }

    #[test]
    fn the_row_index_and_its_fallback_find_every_pair_a_direct_search_finds() {
        // A cloud of 400 particles in a 6 x 6 x 6 box (reach 1), a third of them loose, and then two
        // clusters with empty rows between them, against an all-pairs search. The first cloud with
        // one loose particle flown 10^4 cells off makes the rows far outnumber the cells, which
        // takes the binary search instead of the index.
        let mut state = 12345u64;
        let mut uniform = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut x: Vec<Vec3> =
            (0..400).map(|_| [6.0 * uniform() - 3.0, 6.0 * uniform() - 3.0, 6.0 * uniform()]).collect();
        let mut loose: Vec<bool> = (0..400).map(|k: usize| k.is_multiple_of(3)).collect();
        let bonded = |a: usize, b: usize| (a + b).is_multiple_of(7);
        let direct = |x: &[Vec3], loose: &[bool]| {
            let mut pairs = Vec::new();
            for a in 0..x.len() {
                for b in a + 1..x.len() {
                    let d = sub(x[b], x[a]);
                    if (loose[a] || loose[b]) && dot(d, d) < 1.0 && !bonded(a, b) {
                        pairs.push((a as u32, b as u32));
                    }
                }
            }
            pairs
        };
        let mut c = Collisions::default();
        c.find(&LAW, &x, &loose, bonded);
        assert!(!c.rows.start.is_empty(), "the cloud's rows are indexed");
        assert!(c.pairs.len() > 100, "{} pairs", c.pairs.len());
        assert_eq!(c.pairs, direct(&x, &loose));
        // The low cluster in z lies higher in y, so neither the first nor the last key holds the
        // lowest y, and rows of no cells separate the clusters.
        let clusters: Vec<Vec3> = (0..300)
            .map(|k| {
                let (y, z) = if k < 150 { (2.0, 0.0) } else { (-6.0, 5.0) };
                [6.0 * uniform() - 3.0, y + 2.0 * uniform(), z + 2.0 * uniform()]
            })
            .collect();
        let clusters_loose: Vec<bool> = (0..300).map(|k: usize| k.is_multiple_of(4)).collect();
        c.find(&LAW, &clusters, &clusters_loose, bonded);
        assert!(!c.rows.start.is_empty(), "the clusters' rows are indexed");
        assert!(c.pairs.len() > 100, "{} pairs", c.pairs.len());
        assert_eq!(c.pairs, direct(&clusters, &clusters_loose));
        x.push([0.0, 1e4, 3.0]);
        loose.push(true);
        c.find(&LAW, &x, &loose, bonded);
        assert!(c.rows.start.is_empty(), "a particle 10^4 rows off takes the binary search");
        assert_eq!(c.pairs, direct(&x, &loose));
    }
}
