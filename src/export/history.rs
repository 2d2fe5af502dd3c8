//! A run's time history as CSV: energy terms, momentum and the projectile's state, units in the
//! column names.

use super::csv_text::csv_text;
use crate::solver::RunSummary;

/// The history rows of a run, one per sample.
pub fn history_csv(summary: &RunSummary) -> String {
    let with_projectile = summary.history.first().is_some_and(|s| s.projectile.is_some());
    let mut header: Vec<&str> = vec![
        "time_s",
        "step",
        "dt_s",
        "kinetic_energy_j",
        "projectile_kinetic_energy_j",
        "internal_energy_j",
        "viscous_energy_j",
        "hourglass_energy_j",
        "contact_energy_j",
        "boundary_work_j",
        "energy_error_j",
        "momentum_x_kg_m_s",
        "momentum_y_kg_m_s",
        "momentum_z_kg_m_s",
        "max_speed_m_s",
        "strain_energy_j",
        "plastic_work_j",
        "compaction_work_j",
        "fracture_energy_j",
        "rod_spring_energy_j",
        "rod_friction_work_j",
        "particle_spring_energy_j",
        "particle_damping_work_j",
        "particle_friction_work_j",
        "fragment_kinetic_energy_j",
    ];
    if with_projectile {
        header.extend([
            "projectile_tip_x_m",
            "projectile_tip_y_m",
            "projectile_tip_z_m",
            "projectile_velocity_x_m_s",
            "projectile_velocity_y_m_s",
            "projectile_velocity_z_m_s",
            "contact_force_x_n",
            "contact_force_y_n",
            "contact_force_z_n",
        ]);
    }
    let rows = summary.history.iter().map(|s| {
        let e = &s.energy;
        let mut row = vec![s.time_s, s.step as f64, s.dt_s, e.kinetic_j, e.projectile_kinetic_j, e.internal_j];
        row.extend([e.viscous_j, e.hourglass_j, e.contact_j, e.boundary_work_j, e.balance_error_j()]);
        row.extend(s.momentum_kg_m_s);
        row.push(s.max_speed_m_s);
        let p = &e.partition;
        row.extend([p.strain_j, p.plastic_j, p.compaction_j, p.fracture_j, p.rod_spring_j, p.rod_friction_j]);
        row.extend([p.particle_spring_j, p.particle_damping_j, p.particle_friction_j, p.fragment_kinetic_j]);
        if let Some(p) = &s.projectile {
            row.extend(p.tip_m.iter().chain(&p.velocity_m_s).chain(&p.contact_force_n));
        }
        row.iter()
            .enumerate()
            .map(|(k, v)| if k == 1 { s.step.to_string() } else { format!("{v:e}") })
            .collect::<Vec<String>>()
    });
    csv_text(std::iter::once(header.into_iter().map(String::from).collect()).chain(rows))
}
