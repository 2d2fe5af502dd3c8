//! A campaign's claims (`[[analysis.claims]]`), each judged from its fields' comparisons at each
//! point (docs/ENSEMBLE.md §3). "Holds" needs the evidence the claim asks for: equivalence (TOST at
//! the level) for "equivalent", a difference beyond the noise in its direction and beyond the margin
//! for "greater", "less" or "differs". A claim over several field types holds only if it holds for
//! each (an intersection-union test: no adjustment is needed for the "all"). Where neither the claim
//! nor its contrary is shown, it is undecided at this n.

use super::analysis::{Claim, Expect};
use super::compare::{Comparison, Verdict};
use serde::Serialize;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ClaimVerdict {
    Holds,
    DoesNotHold,
    Undecided,
}

impl ClaimVerdict {
    pub fn name(self) -> &'static str {
        match self {
            ClaimVerdict::Holds => "holds",
            ClaimVerdict::DoesNotHold => "does not hold",
            ClaimVerdict::Undecided => "undecided at this n",
        }
    }
}

/// One claim at one point: each field's comparison (none where a group had no runs) and the verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ClaimResult {
    pub claim: Claim,
    pub point: String,
    pub fields: Vec<(String, Option<Comparison>)>,
    pub verdict: ClaimVerdict,
}

/// What one field's comparison shows, as a claim reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shown {
    Within,
    Above,
    Below,
    Nothing,
}

fn shown(c: &Comparison, margin: f64) -> Shown {
    let side = if c.difference > 0.0 { Shown::Above } else { Shown::Below };
    match c.verdict {
        // No spread: the difference is exact, so it is within the margin or it is not.
        Verdict::NoVariation if c.difference.abs() < margin => Shown::Within,
        Verdict::NoVariation => side,
        Verdict::Equivalent | Verdict::DiffersWithinMargin => Shown::Within,
        Verdict::Differs => side,
        _ => Shown::Nothing,
    }
}

pub fn judge(claim: &Claim, point: &str, fields: Vec<(String, Option<Comparison>)>) -> ClaimResult {
    let each: Vec<Shown> =
        fields.iter().map(|(_, c)| c.as_ref().map_or(Shown::Nothing, |c| shown(c, claim.margin))).collect();
    let all = |s: &[Shown]| each.iter().all(|e| s.contains(e));
    let any = |s: &[Shown]| each.iter().any(|e| s.contains(e));
    let verdict = match claim.expect {
        Expect::Equivalent if all(&[Shown::Within]) => ClaimVerdict::Holds,
        Expect::Equivalent if any(&[Shown::Above, Shown::Below]) => ClaimVerdict::DoesNotHold,
        Expect::Greater if all(&[Shown::Above]) => ClaimVerdict::Holds,
        Expect::Greater if any(&[Shown::Within, Shown::Below]) => ClaimVerdict::DoesNotHold,
        Expect::Less if all(&[Shown::Below]) => ClaimVerdict::Holds,
        Expect::Less if any(&[Shown::Within, Shown::Above]) => ClaimVerdict::DoesNotHold,
        Expect::Differs if all(&[Shown::Above, Shown::Below]) => ClaimVerdict::Holds,
        Expect::Differs if any(&[Shown::Within]) => ClaimVerdict::DoesNotHold,
        _ => ClaimVerdict::Undecided,
    };
    ClaimResult { claim: claim.clone(), point: point.to_string(), fields, verdict }
}
