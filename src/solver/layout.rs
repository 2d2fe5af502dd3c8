//! How the pairs of both passes are laid out: in the vector lanes of `tiles`, where the body is a
//! lattice that fills them, or row by row (the scalar scatter of `forces` and `kinematics`), which
//! serves any body. Decided here alone, at the start and after every reference update, and recorded
//! in the run's summary. The two give the same pair terms and differ only in the order in which a
//! particle's terms are summed (docs/MODEL.md §6).

use super::reference::ReferencePairs;
use super::tiles::PairTiles;
use serde::{Deserialize, Serialize};

/// Which layout a scene asks for (`[numerics] pair_layout`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PairLayoutChoice {
    /// The lanes where the body takes them, else the rows.
    #[default]
    Auto,
    /// The rows whatever the body: the plain scalar path, to compare against or to rule the lanes out.
    Rows,
}

/// The layout a run used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PairLayout {
    /// Row by row, in every reference configuration.
    #[default]
    Rows,
    /// In the lanes of `tiles`, in every reference configuration.
    Tiles,
    /// The lanes in some reference configurations and the rows in others: a reference update found
    /// the updated body no longer a lattice (or again one).
    Mixed,
}

impl PairLayout {
    /// The layout of a run that has used `self` so far and now takes `next`.
    pub fn then(self, next: PairLayout) -> PairLayout {
        if self == next { self } else { PairLayout::Mixed }
    }
}

/// The layout of one reference configuration: the tiles, if taken, and why.
pub struct Decision {
    pub tiles: Option<PairTiles>,
    pub layout: PairLayout,
    pub why: String,
}

/// The one place that decides the layout of a reference configuration. The lanes run with or without
/// AVX2 (`simd`; the two builds give the same bits), so the machine does not enter here.
pub fn choose(
    choice: PairLayoutChoice,
    pairs: &ReferencePairs,
    spacing: f64,
    mass: &[f64],
    volume: &[f64],
) -> Decision {
    if choice == PairLayoutChoice::Rows {
        return Decision {
            tiles: None,
            layout: PairLayout::Rows,
            why: "pair_layout = \"rows\" forces the rows".into(),
        };
    }
    match PairTiles::build(pairs, spacing, mass, volume) {
        Ok(tiles) => {
            let why = format!("a lattice: the lanes take {:.1} % of the pairs", 100.0 * tiles.coverage(pairs));
            Decision { tiles: Some(tiles), layout: PairLayout::Tiles, why }
        }
        Err(why) => Decision { tiles: None, layout: PairLayout::Rows, why },
    }
}
