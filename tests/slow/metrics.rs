//! The coarse paper target on the irregular packings: jittered, and turned about the impact axis.

use crate::support::coarse_paper_target;
use heterosph::solver::StopReason;

#[test]
fn a_jittered_packing_perforates_with_a_closed_balance_and_breaks_the_symmetry() {
    // The most irregular packing a scene may ask for, with bonds cut by stretch (the Hanchak model):
    // every neighbourhood differs, so this is the hard case for the shape matrices and the contact.
    let (_, regular) = coarse_paper_target("300e-6", "", "separation = \"stretch\"");
    let (summary, m) = coarse_paper_target("300e-6", "jitter_spacings = 0.25", "separation = \"stretch\"");
    let (v_regular, v) =
        (regular.projectile.unwrap().residual_velocity_m_s, m.projectile.unwrap().residual_velocity_m_s);
    println!(
        "jittered: {:?}, V_r {v:.1} m/s (regular {v_regular:.1}), A {:.2e} (regular {:.2e}), energy error {:.2e}",
        summary.stop_reason,
        m.symmetry.asymmetry_index,
        regular.symmetry.asymmetry_index,
        summary.max_relative_energy_error
    );
    assert!(!matches!(summary.stop_reason, StopReason::Diverged(_)), "{:?}", summary.stop_reason);
    assert!(m.projectile.unwrap().perforated);
    // The energy gate of docs/MODEL.md §6.
    assert!(summary.max_relative_energy_error < 0.02, "energy error {}", summary.max_relative_energy_error);
    // The packing reached the solver: the regular plate keeps its D4 symmetry to round-off, the
    // jittered one cracks along its own weak paths (0.11 measured; 0.01 is far above round-off and
    // far below it). The regular plate's round-off grows in the crushed flow under the nose: A is
    // 1.0e-12 at 40 us, 1.2e-12 at 80 us, 1.4e-9 at 150 us and 1.35e-6 at 300 us (2026-12-25), an
    // e-folding time of about 20 us from 1e-12 when the comminuted zone forms. An asymmetry of the
    // model would be born at its own size, not at 1e-12; 1e-5 bounds this growth at 300 us.
    assert!(regular.symmetry.asymmetry_index < 1e-5 && m.symmetry.asymmetry_index > 0.01, "{:?}", m.symmetry);
}

#[test]
fn a_turned_lattice_perforates_with_a_closed_balance() {
    // The lattice turned by 30 degrees about the impact axis and cut to the block: the rod meets rows
    // that no longer run along the block's edges, and the fixed edges are ragged. The same gates as
    // the jittered packing's (the cracks' turn is measured at full scale, docs/VALIDATION.md).
    let (summary, m) = coarse_paper_target("300e-6", "lattice_angle_deg = 30", "separation = \"stretch\"");
    println!(
        "turned: {:?}, V_r {:.1} m/s, A {:.2e}, energy error {:.2e}",
        summary.stop_reason,
        m.projectile.unwrap().residual_velocity_m_s,
        m.symmetry.asymmetry_index,
        summary.max_relative_energy_error
    );
    assert!(!matches!(summary.stop_reason, StopReason::Diverged(_)), "{:?}", summary.stop_reason);
    assert!(m.projectile.unwrap().perforated);
    // The energy gate of docs/MODEL.md §6.
    assert!(summary.max_relative_energy_error < 0.02, "energy error {}", summary.max_relative_energy_error);
}
