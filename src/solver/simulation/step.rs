//! One velocity-Verlet step (docs/MODEL.md §1) and its passes: the CFL time step, the kicks and
//! drift, prescribed velocities, the bond update, pass 1 (F, its rate and the stress), the
//! divergence checks, pass 2 (pair forces, §5; projectile and particle contact, §4) and the energy
//! that viscosity, hourglass control and contact take.

use super::{Simulation, contact_box};
use crate::solver::comminuted::ZoneInputs;
use crate::solver::forces::{ForceInputs, ParticleForce, pair_forces};
use crate::solver::kinematics::lanes::{PointInputs, update_material_points};
use crate::solver::kinematics::{admissible, gradient_sums};
use crate::solver::simd::LANES;
use crate::solver::tensor::{Mat3, Vec3, dot, scale, sub};
use rayon::prelude::*;
use std::time::Instant;

impl Simulation {
    /// The time step for the current state: the CFL limit C H / (c_max + |v|_max), with the
    /// projectile's speed counted in |v|_max, and at most half a radian of the penalty spring's
    /// oscillation (12 steps a period). c_max is the largest over the body's particles of
    /// sqrt(c_t^2 + c_hg^2): c_t from the particle's tangent stiffness (the EOS's dense branch is
    /// five times stiffer than its elastic one for HJC's constants) and c_hg from its hourglass
    /// springs (`hourglass_wave_speeds`); stiffnesses acting on one mass add, and so do their
    /// squared frequencies.
    pub fn stable_time_step(&self) -> f64 {
        let (material, points, det_f, active, hourglass) =
            (&self.material, &self.material_point, &self.det_f, &self.active, &self.hourglass_speed);
        let (strength, dilation) = (&self.strength_factor, &self.dilation);
        let zone = &self.comminuted;
        let fastest_wave = (0..points.len())
            .into_par_iter()
            .map(|i| {
                if !active[i] || zone.is_current(i) {
                    return 0.0;
                }
                let c = material.wave_speed_of(&points[i], dilation[i] * det_f[i], strength[i]);
                (c * c + hourglass[i] * hourglass[i]).sqrt()
            })
            .reduce(|| 0.0, f64::max);
        // The current mode's particles: the same wave speed at their J, over their current support
        // (a compacted particle's is shorter), taken as a faster wave over the support H; a
        // comminuted particle has no hourglass springs, and one without partners nothing to resolve.
        let support = self.constants.support;
        let fastest_wave = zone
            .current()
            .par_iter()
            .enumerate()
            .map(|(k, &i)| {
                let i = i as usize;
                if zone.partners(k) == 0 {
                    return 0.0;
                }
                let c = material.wave_speed_of(&points[i], points[i].log_volume.exp(), strength[i]);
                let hg = if points[i].comminuted { 0.0 } else { hourglass[i] };
                (c * c + hg * hg).sqrt() * support / (2.0 * zone.smoothing(k))
            })
            .reduce(|| 0.0, f64::max)
            .max(fastest_wave);
        let mut max_speed = self.max_speed();
        // Particle contact limits the step once loose particles exist (those of the last step: a bond
        // that breaks in this step's update is seen by the next step's, as the CFL sees last step's F).
        let mut contact_limit = self.collision.filter(|_| self.any_loose).map_or(f64::INFINITY, |c| 0.5 / c.frequency);
        if let Some(p) = &self.projectile {
            max_speed = max_speed.max(dot(p.body.velocity, p.body.velocity).sqrt());
            contact_limit = contact_limit.min(0.5 / p.contact.frequency());
        }
        let cfl = self.numerics.dt_safety * self.constants.support / (fastest_wave + max_speed);
        cfl.min(contact_limit)
    }

    /// One velocity-Verlet step (docs/MODEL.md §1). Returns the divergence if the new state is unphysical.
    pub fn step(&mut self) -> Result<(), String> {
        let started = Instant::now();
        let result = self.advance();
        self.phase_times.step_s += started.elapsed().as_secs_f64();
        result
    }

    /// The step itself, untimed as a whole.
    fn advance(&mut self) -> Result<(), String> {
        let dt = self.stable_time_step();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(format!("time step {dt:e} s is not positive and finite"));
        }
        // A step a million times shorter than the first means the run can no longer finish.
        let first = *self.first_dt.get_or_insert(dt);
        if dt < 1e-6 * first {
            return Err(format!("time step collapsed to {dt:e} s (first step {first:e} s)"));
        }
        self.dt = dt;
        let half = 0.5 * dt;
        let mut old_boundary_forces = std::mem::take(&mut self.boundary_force_buffer);
        old_boundary_forces.clear();
        old_boundary_forces.extend(self.constraints.iter().map(|c| self.force[c.particle as usize].total));
        // Half kick, the extrapolated velocity for the rates, drift.
        let (force, mass) = (&self.force, &self.mass);
        (&mut self.velocity, &mut self.velocity_estimate, &mut self.position).into_par_iter().enumerate().for_each(
            |(i, (v, v_est, x))| {
                let kick = scale(half / mass[i], force[i].total);
                *v = [v[0] + kick[0], v[1] + kick[1], v[2] + kick[2]];
                *v_est = [v[0] + kick[0], v[1] + kick[1], v[2] + kick[2]];
                *x = [x[0] + dt * v[0], x[1] + dt * v[1], x[2] + dt * v[2]];
            },
        );
        if let Some(p) = &mut self.projectile {
            let kick = scale(half / p.body.mass, p.force);
            p.body.velocity = [0, 1, 2].map(|a| p.body.velocity[a] + kick[a]);
            p.velocity_estimate = [0, 1, 2].map(|a| p.body.velocity[a] + kick[a]);
            p.body.tip = [0, 1, 2].map(|a| p.body.tip[a] + dt * p.body.velocity[a]);
        }
        // Prescribed components: velocities set, positions moved with them (the drift above used the
        // unconstrained half-step velocity, so redo it from the previous position).
        for c in &self.constraints {
            let i = c.particle as usize;
            for a in 0..3 {
                if c.mask[a] {
                    let drifted_with = self.velocity[i][a];
                    self.position[i][a] += dt * (c.velocity[a] - drifted_with);
                    self.velocity[i][a] = c.velocity[a];
                    self.velocity_estimate[i][a] = c.velocity[a];
                }
            }
        }
        self.mirror_motion();
        // Bonds first: F, the stress and P B of pass 1 and the forces of pass 2 must use the same bond
        // weights, or the booked stress power and the forces' work differ by P ds/dt every step (a
        // first-order energy error that reached 30 % of E0 where crushed particles lose their bonds).
        let bonding = Instant::now();
        if self.reference_update_due() {
            self.update_reference();
        }
        self.update_bonds();
        self.refresh_current_mode(false);
        let bonded = Instant::now();
        self.compute_stress(dt);
        let stressed = Instant::now();
        self.phase_times.bonds_s += (bonded - bonding).as_secs_f64();
        self.phase_times.stress_s += (stressed - bonded).as_secs_f64();
        if let Some(i) = self.det_f.iter().position(|d| d.is_nan()) {
            return Err(format!("non-finite state at particle {i}, t = {:.6e} s", self.time + dt));
        }
        let too_fast = |v: &Vec3| {
            let speed = dot(*v, *v).sqrt();
            speed.is_nan() || speed > self.speed_bound
        };
        if let Some(i) = self.velocity.iter().position(too_fast) {
            return Err(format!(
                "particle {i} at t = {:.6e} s moves at {:.4e} m/s, beyond the bound {:.4e} m/s",
                self.time + dt,
                dot(self.velocity[i], self.velocity[i]).sqrt(),
                self.speed_bound
            ));
        }
        // A particle removed here leaves the continuum at once: its bonds go before the forces, whose
        // pairs would otherwise still see its out-of-bounds F in the hourglass and viscous terms, and
        // a comminuted one takes its place in the current mode's pairs. Only its bonds: re-weighting
        // the others by this step's damage would bring back the lag mended above.
        let removed = self.remove_unphysical_particles();
        if self.comminute_crushed_particles() | removed {
            let detaching = Instant::now();
            self.detach_deleted();
            self.reassemble_current_mode();
            self.phase_times.bonds_s += detaching.elapsed().as_secs_f64();
        }
        self.compute_forces(dt);
        if let Some(p) = &mut self.projectile {
            // Newton's third law, summed in particle order so that the sum is reproducible. With
            // mirror planes the rod meets every image of the modelled part: the force along each
            // plane's normal cancels, and the rest is the part's times their number.
            let (real, copies) = (self.ghosts.real, self.ghosts.symmetry.multiplicity() as f64);
            let mut total = [0.0; 3];
            for f in &self.force[..real] {
                for (t, c) in total.iter_mut().zip(f.contact) {
                    *t -= c;
                }
            }
            for a in self.ghosts.symmetry.axes() {
                total[a] = 0.0;
            }
            let total = total.map(|t| copies * t);
            p.force = total;
            let kick = scale(half / p.body.mass, total);
            p.body.velocity = [0, 1, 2].map(|a| p.body.velocity[a] + kick[a]);
        }
        // Second half kick.
        let (force, mass) = (&self.force, &self.mass);
        self.velocity.par_iter_mut().enumerate().for_each(|(i, v)| {
            let kick = scale(half / mass[i], force[i].total);
            *v = [v[0] + kick[0], v[1] + kick[1], v[2] + kick[2]];
        });
        // Work of the reactions that hold the prescribed components: the internal force there does
        // work -f.dx on the boundary, trapezoidal in time over the step's displacement.
        for (c, old) in self.constraints.iter().zip(&old_boundary_forces) {
            let new = self.force[c.particle as usize].total;
            for a in 0..3 {
                if c.mask[a] {
                    self.boundary_work -= 0.5 * (old[a] + new[a]) * dt * c.velocity[a];
                    self.velocity[c.particle as usize][a] = c.velocity[a];
                }
            }
        }
        self.boundary_force_buffer = old_boundary_forces;
        self.mirror_motion();
        self.time += dt;
        self.steps += 1;
        Ok(())
    }

    pub(super) fn apply_constraints(&mut self) {
        for c in &self.constraints {
            for a in 0..3 {
                if c.mask[a] {
                    self.velocity[c.particle as usize][a] = c.velocity[a];
                }
            }
        }
    }

    /// Pass 1: F, Ḟ, stress update and P B for every particle. The rate Ḟ uses the drift velocity
    /// v^{n+1/2} (central difference, as LS-DYNA) rather than LAMMPS's extrapolated v^{n+1}: the
    /// strain increment is then exactly the one of the positions, and the stress stays consistent
    /// with F, which closes the energy balance to second order.
    pub(super) fn compute_stress(&mut self, dt: f64) {
        let (pairs, volume, x, v_half, b) =
            (&self.pairs, &self.volume, &self.position, &self.velocity, &self.shape_inverse);
        let (material, crack_band, bonds, active) = (&self.material, &self.crack_band, &self.bonds, &self.active);
        if let Some(tiles) = &mut self.tiles {
            tiles.sum_gradients(bonds, &mut self.stale_bond_rows, x, v_half);
        }
        let lanes = self.tiles.as_ref();
        let (strength, dilation, zone) = (&self.strength_factor, &self.dilation, &self.comminuted);
        let real = self.ghosts.real;
        // Groups of LANES particles in index order, so the groups, and each particle's bits, do not
        // depend on the thread count.
        (
            self.material_point.par_chunks_mut(LANES),
            self.deformation_gradient.par_chunks_mut(LANES),
            self.det_f.par_chunks_mut(LANES),
            self.pk1_corrected.par_chunks_mut(LANES),
            self.undamaged.par_chunks_mut(LANES),
            self.plastic_strain.par_chunks_mut(LANES),
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(group, (points, f_out, det_out, pk1_out, undamaged_out, plastic_out))| {
                let first = group * LANES;
                let mut inputs = [None; LANES];
                for (l, input) in inputs.iter_mut().enumerate().take(points.len()) {
                    let i = first + l;
                    // The current mode's particles are advanced by `update_current_mode`, and the
                    // ghosts take their sources' state (`mirror_points`).
                    if !active[i] || zone.is_current(i) || i >= real {
                        continue;
                    }
                    let sums = match lanes {
                        Some(tiles) => tiles.gradient_sums_of(pairs, i, &bonds[i], volume, x, v_half),
                        None => gradient_sums(pairs.of(i), &bonds[i], volume, x, v_half),
                    };
                    *input = Some(PointInputs {
                        sums,
                        shape_inverse: &b[i],
                        reference_volume: volume[i],
                        dilation: dilation[i],
                        band_width: crack_band[i],
                        strength: strength[i],
                    });
                }
                let states = update_material_points(material, points, &inputs[..points.len()], dt);
                for (l, state) in states.into_iter().take(points.len()).enumerate() {
                    (f_out[l], det_out[l], pk1_out[l]) = match state {
                        Some(s) if admissible(s.det_f) => (s.deformation_gradient, s.det_f, s.pk1_corrected),
                        // A particle past the bounds keeps its last admissible F, whose rotation turns
                        // its stress into the current frame if it is comminuted.
                        Some(s) => (f_out[l], s.det_f, s.pk1_corrected),
                        // A particle out of the continuum, or in the current mode, keeps its F here.
                        None => (f_out[l], 1.0, Mat3::ZERO),
                    };
                    // What the hourglass control of pass 2 reads of the new state.
                    (undamaged_out[l], plastic_out[l]) = (1.0 - points[l].damage(), points[l].plastic_strain);
                }
            });
        self.mirror_points();
        self.update_current_mode(dt);
    }

    /// Pass 2: pair forces, contact, and the energy that viscosity, hourglass control and contact
    /// take over the step (trapezoidal in time over the drift dx = dt v^{n+1/2}, relative to the
    /// projectile's drift for contact).
    pub(super) fn compute_forces(&mut self, dt: f64) {
        let input = ForceInputs {
            constants: self.constants,
            mass: &self.mass,
            volume: &self.volume,
            position: &self.position,
            velocity: &self.velocity_estimate,
            deformation_gradient: &self.deformation_gradient,
            pk1_corrected: &self.pk1_corrected,
            undamaged: &self.undamaged,
            plastic_strain: &self.plastic_strain,
        };
        let started = Instant::now();
        match &mut self.tiles {
            Some(tiles) => {
                tiles.pair_forces(&self.pairs, &self.bonds, &mut self.stale_bond_rows, &input, &mut self.new_force)
            }
            None => pair_forces(&self.pairs, &self.bonds, &input, &mut self.new_force),
        }
        let zone_input = ZoneInputs { constants: self.constants, mass: &self.mass, velocity: &self.velocity_estimate };
        self.comminuted.add_forces(&zone_input, &mut self.new_force);
        let paired = Instant::now();
        self.phase_times.pair_forces_s += (paired - started).as_secs_f64();
        self.collide();
        let contact = self.projectile.map(|p| (p, contact_box(&p)));
        // The rod meets the real particles; their images meet it in the mirrored part.
        let real = self.ghosts.real;
        let (v_half, mass, x, v_est) = (&self.velocity, &self.mass, &self.position, &self.velocity_estimate);
        (
            &mut self.force,
            &mut self.new_force,
            &mut self.viscous_energy,
            &mut self.hourglass_energy,
            &mut self.contact_energy,
        )
            .into_par_iter()
            .enumerate()
            .for_each(|(i, (force, new, e_visc, e_hg, e_contact))| {
                let mut relative_drift = scale(dt, v_half[i]);
                if let Some((p, (lower, upper))) = &contact {
                    if i < real && (0..3).all(|a| x[i][a] >= lower[a] && x[i][a] <= upper[a]) {
                        let surface = p.body.shape.surface_point(p.body.tip, p.body.axis, x[i]);
                        (new.contact, new.contact_friction) =
                            p.contact.force_parts(surface, mass[i], sub(v_est[i], p.velocity_estimate));
                        new.total = [0, 1, 2].map(|a| new.total[a] + new.contact[a]);
                    }
                    relative_drift = sub(relative_drift, scale(dt, p.body.velocity));
                }
                let dx = scale(dt, v_half[i]);
                // The work of a force over the drift, trapezoidal in time.
                let work = |old: Vec3, new: Vec3, drift: Vec3| -dot([0, 1, 2].map(|a| 0.5 * (old[a] + new[a])), drift);
                let spring = |f: &ParticleForce| sub(sub(f.collision, f.collision_damping), f.collision_friction);
                if new.collision != [0.0; 3] || force.collision != [0.0; 3] {
                    new.total = [0, 1, 2].map(|a| new.total[a] + new.collision[a]);
                }
                // The parts also where the dashpot cancels the spring (a zero total): each is booked.
                let parts = |f: &ParticleForce| [f.collision, f.collision_damping, f.collision_friction];
                if parts(new) != [[0.0; 3]; 3] || parts(force) != [[0.0; 3]; 3] {
                    e_contact.particle_spring += work(spring(force), spring(new), dx);
                    e_contact.particle_damping += work(force.collision_damping, new.collision_damping, dx);
                    e_contact.particle_friction += work(force.collision_friction, new.collision_friction, dx);
                }
                *e_visc += work(force.viscous, new.viscous, dx);
                *e_hg += work(force.hourglass, new.hourglass, dx);
                let rod_spring = |f: &ParticleForce| sub(f.contact, f.contact_friction);
                e_contact.rod_spring += work(rod_spring(force), rod_spring(new), relative_drift);
                e_contact.rod_friction += work(force.contact_friction, new.contact_friction, relative_drift);
            });
        std::mem::swap(&mut self.force, &mut self.new_force);
        self.mirror_forces();
        self.phase_times.contact_s += paired.elapsed().as_secs_f64();
    }

    /// Particle-particle contact forces into `new_force[..].collision`, summed in the sorted pair
    /// order whatever the thread count.
    fn collide(&mut self) {
        let Some(law) = &self.collision else {
            return;
        };
        // A comminuted particle touches through the current mode's SPH forces, not through contact.
        let member = self.comminuted.members();
        for (loose, &m) in self.loose.iter_mut().zip(member) {
            *loose &= !m;
        }
        let active = &self.active;
        self.any_loose = self.loose.iter().any(|&l| l);
        let (pairs, bonds) = (&self.pairs, &self.bonds);
        let bonded = |a: usize, b: usize| {
            member[a] || member[b] || active[a] && active[b] && pairs.of(a).find(b).is_some_and(|k| bonds[a][k] > 0.0)
        };
        self.collisions.find(law, &self.position, &self.loose, bonded);
        // The touch distance of a pair comes from where it started, whatever the reference now is: a
        // reference update must not move where contact begins (a compressed pair would lose its
        // spring's energy).
        let (x, x0, v, mass) = (&self.position, &self.initial_position, &self.velocity_estimate, &self.mass);
        for &(a, b) in &self.collisions.pairs {
            let (a, b) = (a as usize, b as usize);
            let cut_at = self.cut_distance.get(&(a as u32, b as u32)).copied().unwrap_or(f64::INFINITY);
            let touch = law.touch_distance(sub(x0[b], x0[a])).min(cut_at);
            let f = law.force_parts(sub(x[b], x[a]), sub(v[b], v[a]), mass[a], mass[b], touch);
            for (particle, sign) in [(a, 1.0), (b, -1.0)] {
                let on = &mut self.new_force[particle];
                for k in 0..3 {
                    on.collision[k] += sign * f.total[k];
                    on.collision_damping[k] += sign * f.damping[k];
                    on.collision_friction[k] += sign * f.friction[k];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use crate::solver::LinearElastic;
    use crate::solver::tensor::norm;

    /// An elastic 5 x 5 x 5 block at rest and, 3 dx above it (beyond the kernel support, so never
    /// bonded to it), a 2 x 2 x 2 cube flying down at 50 m/s, its particles marked loose. Steps until
    /// the cube has bounced or passed: returns the cube's mean z velocity, the closest approach of a
    /// cube particle to a block particle (m), and the worst momentum and energy errors.
    fn drop_cube(particle_contact: bool, damping_ratio: f64, dt_safety: f64) -> (f64, f64, f64, f64) {
        let d = drop_cube_sliding(particle_contact, damping_ratio, 0.0, 0.0, dt_safety);
        (d.velocity[2], d.closest, d.momentum_error, d.energy_error)
    }

    /// What `drop_cube_sliding` measures at the end.
    struct Drop {
        /// The cube's mean velocity (m/s).
        velocity: Vec3,
        closest: f64,
        momentum_error: f64,
        energy_error: f64,
        /// Energy booked to contact (J).
        contact_j: f64,
    }

    /// `drop_cube` with the cube also moving along x at `lateral` m/s and debris friction `friction`.
    fn drop_cube_sliding(
        particle_contact: bool,
        damping_ratio: f64,
        friction: f64,
        lateral: f64,
        dt_safety: f64,
    ) -> Drop {
        let text = format!(
            "[block]\nsize_m = [0.05, 0.05, 0.05]\nspacing_m = 0.01\n\
             [material]\ndensity_kg_m3 = 2207.0\nbulk_modulus_pa = 14.15e9\nshear_modulus_pa = 12.92e9\n\
             [contact]\nparticles = {particle_contact}\nparticle_damping_ratio = {damping_ratio}\n\
             particle_friction = {friction}\n\
             [numerics]\nend_time_s = 1e-3\ndt_safety = {dt_safety}\n"
        );
        let scene = Scene::parse(&text, std::path::Path::new("cube.toml")).unwrap();
        let mut setup = scene.setup();
        let block = setup.body.position.len();
        let cell_mass = setup.body.mass[0];
        for k in 0..8 {
            let (x, y, z) = ((k % 2) as f64, ((k / 2) % 2) as f64, (k / 4) as f64);
            setup.body.position.push([0.02 + 0.01 * x, 0.02 + 0.01 * y, 0.045 + 0.03 + 0.01 * z]);
            setup.body.mass.push(cell_mass);
            setup.body.volume.push(setup.body.volume[0]);
            setup.body.strength_factor.push(1.0);
            setup.body.velocity.push([lateral, 0.0, -50.0]);
        }
        let mut sim = Simulation::new(setup).unwrap();
        sim.loose[block..].iter_mut().for_each(|l| *l = true);
        let p0 = sim.momentum();
        let scale_p = norm(p0);
        let (mut closest, mut momentum_error, mut energy_error) = (f64::INFINITY, 0.0f64, 0.0f64);
        let cube_velocity = |sim: &Simulation| {
            let sum = sim.velocity[block..].iter().fold([0.0; 3], |s, v| [s[0] + v[0], s[1] + v[1], s[2] + v[2]]);
            scale(1.0 / 8.0, sum)
        };
        // 3 dx to close at 50 m/s is 600 us; stop once the cube moves up again and is clear.
        while sim.time() < 2e-3 {
            sim.step().unwrap();
            for a in &sim.position[block..] {
                for b in &sim.position[..block] {
                    closest = closest.min(norm(sub(*a, *b)));
                }
            }
            momentum_error = momentum_error.max(norm(sub(sim.momentum(), p0)) / scale_p);
            energy_error = energy_error.max(sim.energy().relative_error());
            let lowest = sim.position[block..].iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
            if (cube_velocity(&sim)[2] > 0.0 && lowest > 0.045 + 0.012) || lowest < -0.01 {
                break;
            }
        }
        Drop { velocity: cube_velocity(&sim), closest, momentum_error, energy_error, contact_j: sim.energy().contact_j }
    }

    fn wave_speed() -> f64 {
        LinearElastic { density: 2207.0, bulk_modulus: 14.15e9, shear_modulus: 12.92e9 }.wave_speed()
    }

    #[test]
    fn critically_damped_contact_books_what_it_dissipates() {
        let (elastic, ..) = drop_cube(true, 0.0, 0.1);
        let (v, closest, momentum_error, energy_error) = drop_cube(true, 1.0, 0.1);
        // Critical damping: the cube stops on the block or leaves far slower than elastically.
        assert!(v < 0.5 * elastic, "rebound {v} m/s against {elastic} m/s elastic");
        assert!(closest > 0.009, "closest approach {closest} m");
        assert!(momentum_error < 1e-12, "momentum error {momentum_error:e}");
        // The dashpot's force jumps to c v0 at first touch, which the trapezoidal booking follows less
        // well than a spring's: 2.5 % of E0 at dt_safety 0.1 here, where the collision is all the energy
        // there is (the coarse paper target closes to 0.06 %). The error must fall as dt^2.
        let (_, _, _, half_step_error) = drop_cube(true, 1.0, 0.05);
        let order = (energy_error / half_step_error).log2();
        assert!((1.8..2.3).contains(&order), "energy error {energy_error:e} -> {half_step_error:e} at dt / 2");
    }

    #[test]
    fn loose_particles_bounce_off_the_body_instead_of_passing_through() {
        let (v, closest, momentum_error, energy_error) = drop_cube(true, 0.0, 0.1);
        assert!(v > 0.0, "the cube must bounce back, moves at {v} m/s");
        // Penalty overlap at most v0 / w = 50 m/s dx / sqrt(K / rho) = 0.02 dx for one spring; a few
        // springs in series at most double it, so the centres stay beyond 0.9 dx = 2r - 0.1 dx.
        assert!(closest > 0.009, "closest approach {closest} m");
        // Pair forces are exactly antisymmetric: momentum changes only by round-off.
        assert!(momentum_error < 1e-12, "momentum error {momentum_error:e}");
        // Leapfrog on a spring of frequency w holds its energy to (w dt)^2 / 8 of it, w dt = 0.15 here
        // (w = sqrt(K / rho) / dx, dt = 0.1 H / (c + 50 m/s)): 2.8e-3 at most, and second order in dt.
        let (omega, dt) = ((14.15e9f64 / 2207.0).sqrt() / 0.01, 0.1 * 0.024 / (wave_speed() + 50.0));
        assert!(energy_error < (omega * dt).powi(2) / 8.0, "energy error {energy_error:e}");
        let (_, _, _, half_step_error) = drop_cube(true, 0.0, 0.05);
        let order = (energy_error / half_step_error).log2();
        assert!((1.8..2.2).contains(&order), "energy error {energy_error:e} -> {half_step_error:e} at dt / 2");
        // Control: without particle contact the cube flies through the block, between its particles
        // (dx / sqrt 2 from the nearest).
        let (v, closest, _, _) = drop_cube(false, 0.0, 0.1);
        assert!(v < -49.0 && closest < 0.008, "without contact: v {v} m/s, closest {closest} m");
    }

    #[test]
    fn debris_friction_takes_the_slip_and_books_what_it_dissipates() {
        // An elastic bounce (no dashpot) with the cube sliding at 30 m/s: only friction dissipates.
        let free = drop_cube_sliding(true, 0.0, 0.0, 30.0, 0.1);
        let rough = drop_cube_sliding(true, 0.0, 0.4, 30.0, 0.1);
        println!(
            "frictionless: v {:?}, contact {:.3e} J; mu 0.4: v {:?}, contact {:.3e} J, energy error {:.2e}",
            free.velocity, free.contact_j, rough.velocity, rough.contact_j, rough.energy_error
        );
        // Friction opposes the slip: the cube keeps less of its 30 m/s along x than without it.
        assert!(rough.velocity[0] < free.velocity[0] - 1.0, "{:?} against {:?}", rough.velocity, free.velocity);
        assert!(rough.velocity[0] > 0.0, "Coulomb friction stops the slip, never reverses it: {:?}", rough.velocity);
        // What friction takes is booked to contact, and the ledger still closes: the leapfrog bound of
        // the elastic test, (w dt)^2 / 8, and second order in dt.
        assert!(
            rough.contact_j > free.contact_j.abs() + 1e-3,
            "contact {:e} J against {:e} J",
            rough.contact_j,
            free.contact_j
        );
        let (omega, dt) = ((14.15e9f64 / 2207.0).sqrt() / 0.01, 0.1 * 0.024 / (wave_speed() + 58.3));
        assert!(rough.energy_error < (omega * dt).powi(2) / 8.0, "energy error {:e}", rough.energy_error);
        let half_step = drop_cube_sliding(true, 0.0, 0.4, 30.0, 0.05);
        let order = (rough.energy_error / half_step.energy_error).log2();
        assert!(
            (1.8..2.3).contains(&order),
            "energy error {:e} -> {:e} at dt / 2",
            rough.energy_error,
            half_step.energy_error
        );
        // Friction forces are pair forces too: momentum to round-off.
        assert!(rough.momentum_error < 1e-12, "momentum error {:e}", rough.momentum_error);
    }
}
