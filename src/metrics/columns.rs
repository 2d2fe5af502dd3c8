//! The scalar metrics of a run, by the column names the tables and the statistics use (units in the
//! names), and where a record holds each.

use super::Metrics;
use crate::solver::RunSummary;

/// A metric's value in a record: its metrics and the solver's summary.
pub type MetricOf = fn(&Metrics, &RunSummary) -> f64;

/// The metrics a summary row carries: column name and where the record holds it. A run without a
/// projectile, or one still inside at the end time, has no residual velocity: NaN.
pub const METRICS: [(&str, MetricOf); 13] = [
    ("residual_velocity_m_s", |m, _| m.projectile.map_or(f64::NAN, |p| p.residual_velocity_m_s)),
    ("damaged_fraction_1", |m, _| m.damage.damaged_fraction_1),
    ("mean_damage_1", |m, _| m.damage.mean_damage_1),
    ("front_crater_area_m2", |m, _| m.damage.front_crater_area_m2),
    ("rear_spall_area_m2", |m, _| m.damage.rear_spall_area_m2),
    ("crack_count_1", |m, _| m.damage.crack_count as f64),
    ("asymmetry_index_1", |m, _| m.symmetry.asymmetry_index),
    ("coarse_asymmetry_index_1", |m, _| m.coarse_asymmetry_index),
    ("fourfold_amplitude_1", |m, _| m.angular_spectrum.as_ref().map_or(f64::NAN, |a| a.fourfold_amplitude_1)),
    ("energy_error_1", |_, s| s.max_relative_energy_error),
    ("major_crack_count_1", |m, _| m.cracks.as_ref().map_or(f64::NAN, |c| c.major_crack_count as f64)),
    ("major_crack_area_m2", |m, _| m.cracks.as_ref().map_or(f64::NAN, |c| c.major_crack_area_m2)),
    ("interface_share_1", |m, _| m.cracks.as_ref().map_or(f64::NAN, |c| c.interface_share_1)),
];

/// Metrics a row carries beside `METRICS`, measured against the null group of its point (export's
/// `null_interface_shares`): the share of the null runs' cracks on this job's field interfaces (the
/// share expected if the cracks ignored the field), and the job's own share less it. NaN for a job
/// without interfaces or a point without a null group.
pub const NULL_METRICS: [&str; 2] = ["null_interface_share_1", "interface_excess_1"];

/// Every metric column of a row, in order.
pub fn metric_names() -> impl Iterator<Item = &'static str> {
    METRICS.iter().map(|(n, _)| *n).chain(NULL_METRICS)
}

/// The metrics a campaign's statistics compare by default: every response of the target. Not the
/// energy balance's error (the solver's accuracy, not the concrete's response) nor the null's share
/// on a field's interfaces (the reference `interface_excess_1` is measured from).
pub fn responses() -> impl Iterator<Item = &'static str> {
    metric_names().filter(|n| !matches!(*n, "energy_error_1" | "null_interface_share_1"))
}
