//! The crack measures behind the seed paper's claims (Hušek et al. 2018 §5, docs/ENSEMBLE.md §2):
//! major cracks (b) "splits, with the formation of many major cracks") and the share of the crack
//! area on the interfaces of a field (c) "breaks at the interface of the transition of the laminar
//! field"). Pure functions of cracked cells on the lattice.

use crate::nan;
use crate::scene::Lattice;
use serde::{Deserialize, Serialize};

/// The crack measures of the paper's claims for one run (result.json's `metrics.cracks`).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CrackClaims {
    /// The least span of a major crack: two projectile diameters (m).
    #[serde(deserialize_with = "nan::f64")]
    pub min_span_m: f64,
    pub major_crack_count: usize,
    /// The major cracks' cracked volume over the spacing (m^2).
    #[serde(deserialize_with = "nan::f64")]
    pub major_crack_area_m2: f64,
    /// Each major crack's span (m), largest first.
    #[serde(deserialize_with = "nan::vec")]
    pub major_crack_spans_m: Vec<f64>,
    /// The share of the cracked cells within one spacing of an interface of the run's field; NaN
    /// (null) for a field without interfaces (homogeneous, random) or a block without cracks.
    #[serde(deserialize_with = "nan::f64")]
    pub interface_share_1: f64,
    /// The volume fraction of those interface cells: the share of a crack placed anywhere.
    #[serde(deserialize_with = "nan::f64")]
    pub interface_fraction_1: f64,
}

/// The claims' measures of `cracked` cells, with `selected` the field's selection per cell (None
/// without a field).
pub fn claims(lattice: &Lattice, cracked: &[bool], diameter_m: f64, selected: Option<&[bool]>) -> CrackClaims {
    let min_span_m = 2.0 * diameter_m;
    let major = major_cracks(lattice, cracked, min_span_m);
    let interface = selected.map(|s| interface_cells(lattice, s)).filter(|i| i.iter().any(|&c| c));
    let (interface_share_1, interface_fraction_1) = match &interface {
        Some(i) => (interface_share(cracked, i), i.iter().filter(|&&c| c).count() as f64 / i.len() as f64),
        None => (f64::NAN, f64::NAN),
    };
    CrackClaims {
        min_span_m,
        major_crack_count: major.count,
        major_crack_area_m2: major.crack_area_m2,
        major_crack_spans_m: major.spans_m,
        interface_share_1,
        interface_fraction_1,
    }
}

/// In-plane directions over which a crack's span is measured: every 180/16 = 11.25 degrees, so the
/// span found is within 1 - cos(5.625 deg) = 0.48 % of the largest distance between two of its cells.
const SPAN_DIRECTIONS: usize = 16;

/// The connected sets (6-neighbour lattice, union-find) of cracked cells: per cell its set's root,
/// None where not cracked. `cracked` is in cell order.
pub fn components(lattice: &Lattice, cracked: &[bool]) -> Vec<Option<usize>> {
    let n = cracked.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for i in (0..n).filter(|&i| cracked[i]) {
        let c = lattice.cell(i);
        for a in 0..3 {
            if c[a] + 1 < lattice.counts[a] {
                let mut next = c;
                next[a] += 1;
                let j = lattice.index(next);
                if cracked[j] {
                    let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                    if ri != rj {
                        parent[ri.max(rj)] = ri.min(rj);
                    }
                }
            }
        }
    }
    (0..n).map(|i| cracked[i].then(|| root(&mut parent, i))).collect()
}

/// The cracks that span at least `min_span_m` in the plane of the block.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MajorCracks {
    pub count: usize,
    /// Their cracked volume over the spacing (m^2): a crack band one cell wide has the area of its
    /// crack surface, whatever the spacing, so this converges where a cell count does not.
    pub crack_area_m2: f64,
    /// Each one's span (m), largest first: the largest in-plane extent of its cells, a cell's
    /// width included.
    pub spans_m: Vec<f64>,
    /// Per cell, whether it belongs to a major crack (not serialised).
    #[serde(skip)]
    pub cells: Vec<bool>,
}

/// The major cracks of `cracked` (cell order): connected sets spanning at least `min_span_m` in the
/// plane (the seed paper's study: two projectile diameters).
pub fn major_cracks(lattice: &Lattice, cracked: &[bool], min_span_m: f64) -> MajorCracks {
    let label = components(lattice, cracked);
    let directions: Vec<[f64; 2]> = (0..SPAN_DIRECTIONS)
        .map(|k| {
            let angle = std::f64::consts::PI * k as f64 / SPAN_DIRECTIONS as f64;
            [angle.cos(), angle.sin()]
        })
        .collect();
    // Per set: its cell count and, per direction, the least and largest projection of its cells.
    let mut sets: std::collections::BTreeMap<usize, (usize, Vec<(f64, f64)>)> = std::collections::BTreeMap::new();
    for (i, root) in label.iter().enumerate() {
        let Some(root) = root else { continue };
        let [x, y, _] = lattice.cell(i).map(|c| c as f64 * lattice.spacing);
        let (cells, range) =
            sets.entry(*root).or_insert_with(|| (0, vec![(f64::INFINITY, f64::NEG_INFINITY); SPAN_DIRECTIONS]));
        *cells += 1;
        for ((lo, hi), d) in range.iter_mut().zip(&directions) {
            let p = x * d[0] + y * d[1];
            *lo = lo.min(p);
            *hi = hi.max(p);
        }
    }
    let mut major = MajorCracks { cells: vec![false; cracked.len()], ..MajorCracks::default() };
    let mut major_roots = std::collections::BTreeSet::new();
    let mut cells = 0;
    for (root, (count, range)) in &sets {
        let span = range.iter().map(|(lo, hi)| hi - lo).fold(0.0, f64::max) + lattice.spacing;
        if span >= min_span_m {
            major_roots.insert(*root);
            major.spans_m.push(span);
            cells += count;
        }
    }
    major.spans_m.sort_by(|a, b| b.total_cmp(a));
    major.count = major.spans_m.len();
    major.crack_area_m2 = cells as f64 * lattice.spacing * lattice.spacing;
    for (i, root) in label.iter().enumerate() {
        major.cells[i] = root.is_some_and(|r| major_roots.contains(&r));
    }
    major
}

/// The cells within one spacing of an interface of a field: those with a 6-neighbour on the other
/// side (`selected` in cell order: a projection's selected regions against the rest).
pub fn interface_cells(lattice: &Lattice, selected: &[bool]) -> Vec<bool> {
    (0..selected.len())
        .map(|i| {
            let c = lattice.cell(i);
            (0..3).any(|a| {
                [c[a].checked_sub(1), Some(c[a] + 1).filter(|&n| n < lattice.counts[a])].into_iter().flatten().any(
                    |n| {
                        let mut other = c;
                        other[a] = n;
                        selected[lattice.index(other)] != selected[i]
                    },
                )
            })
        })
        .collect()
}

/// The share of the crack that cracks ignoring the field would put on `interface`: the mean share of
/// the null group's cracked cells on it (runs without a crack do not count; NaN without any).
pub fn null_interface_share(interface: &[bool], null_cracked: &[Vec<bool>]) -> f64 {
    let shares: Vec<f64> =
        null_cracked.iter().map(|c| interface_share(c, interface)).filter(|s| s.is_finite()).collect();
    shares.iter().sum::<f64>() / shares.len() as f64
}

/// The share of the cracked cells that lie on `interface` (NaN without a cracked cell). Cracks that
/// ignored the field would lie on its interfaces as often as the cracks of a run without the field
/// (the null group's, measured with the same `interface`); a fully cracked block gives the interfaces'
/// volume fraction.
pub fn interface_share(cracked: &[bool], interface: &[bool]) -> f64 {
    let crack = cracked.iter().filter(|&&c| c).count();
    let on = cracked.iter().zip(interface).filter(|(c, i)| **c && **i).count();
    if crack == 0 { f64::NAN } else { on as f64 / crack as f64 }
}
