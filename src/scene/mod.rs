//! What is simulated: the scene file (`file`), its validation into a `Scene` (once; after that no
//! code re-checks input), and the particles, material and boundary sets built from it.
//! Does not step time.

pub mod concrete;
pub mod file;
pub mod heterogeneity;
pub mod projectile;
mod symmetry;

pub use crate::lattice::{Lattice, Packing};
use crate::solver::{Body, Constraint, LinearElastic, Material, Numerics, Separation, Setup, Symmetry, tensor::Vec3};
use file::{Axis, Face, SceneFile};
use std::fmt::Debug;
use std::path::{Path, PathBuf};

/// Largest particle count a scene may ask for; beyond it one run would not fit in memory here.
pub const MAX_PARTICLES: usize = 20_000_000;

/// A scene file that cannot be used, with the file, the key and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    // The causes are in the messages, not marked as sources: an error chain printed in full
    // (`{:#}`) would name them twice.
    #[error("{path}: cannot read the scene file: {cause}")]
    Io { path: PathBuf, cause: std::io::Error },
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    #[error("{path}: {invalid}")]
    Invalid { path: PathBuf, invalid: Invalid },
}

/// One rejected value: `[numerics] kappa = 3: must be within [0.75, 2]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {value}: {expected}")]
pub struct Invalid {
    pub key: String,
    pub value: String,
    pub expected: String,
}

fn invalid(key: impl Into<String>, value: impl serde::Serialize + Debug, expected: impl Into<String>) -> Invalid {
    Invalid { key: key.into(), value: file_value(&value), expected: expected.into() }
}

/// A value as the scene file writes it: `"depth_projection"`, not the code's `DepthProjection`.
pub fn file_value(value: &(impl serde::Serialize + Debug)) -> String {
    match toml::Value::try_from(value) {
        Ok(toml::Value::Float(f)) => format!("{f:?}"),
        Ok(v) => v.to_string(),
        Err(_) => format!("{value:?}"),
    }
}

/// A name as the files write it, unquoted: `depth_projection`, `ok`.
pub fn file_name(value: &(impl serde::Serialize + Debug)) -> String {
    match toml::Value::try_from(value) {
        Ok(toml::Value::String(s)) => s,
        _ => file_value(value),
    }
}

/// `value` if it is positive and finite, else the error for `key`.
fn positive(key: String, value: f64) -> Result<f64, Invalid> {
    if value.is_finite() && value > 0.0 { Ok(value) } else { Err(invalid(key, value, "must be positive and finite")) }
}

/// `value` if it is zero or positive and finite, else the error for `key`.
fn non_negative(key: String, value: f64) -> Result<f64, Invalid> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(invalid(key, value, "must be zero or positive, and finite"))
    }
}

/// A validated boundary set.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundarySet {
    pub name: String,
    pub faces: Vec<Face>,
    pub layers: usize,
    pub velocity: Vec3,
    pub mask: [bool; 3],
}

/// A validated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    pub lattice: Lattice,
    pub packing: Packing,
    pub material: Material,
    pub initial_velocity: Vec3,
    pub boundaries: Vec<BoundarySet>,
    pub projectile: Option<projectile::ProjectileSpec>,
    /// Particle-particle contact (`[contact] particles`).
    pub collision: Option<crate::solver::CollisionLaw>,
    pub heterogeneity: Option<crate::heterogeneity::FieldSpec>,
    pub numerics: Numerics,
    /// The mirror planes the block is cut at (`[block] symmetry_planes`): the lattice is the
    /// modelled part's, on the planes' positive sides, and the results the whole body's.
    pub symmetry: Symmetry,
    /// The file as read, for the record in result files.
    pub file: SceneFile,
}

impl Scene {
    /// Reads, parses and validates a scene file; every error names the file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|cause| SceneError::Io { path: path.into(), cause })?;
        Scene::parse(&text, path)
    }

    /// Parses and validates scene text; `path` names it in errors and gives the default name.
    pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
        let file: SceneFile =
            toml::from_str(text).map_err(|e| SceneError::Parse { path: path.into(), message: e.to_string() })?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Scene::validate(file, &stem).map_err(|invalid| SceneError::Invalid { path: path.into(), invalid })
    }

    /// Validates a parsed file; `default_name` names the scene when the file does not.
    pub fn validate(file: SceneFile, default_name: &str) -> Result<Scene, Invalid> {
        let lattice = validate_block(&file.block)?;
        let packing = validate_packing(&file.block)?;
        let m = &file.material;
        for (key, value) in [
            ("density_kg_m3", m.density_kg_m3),
            ("bulk_modulus_pa", m.bulk_modulus_pa),
            ("shear_modulus_pa", m.shear_modulus_pa),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid(format!("[material] {key}"), value, "must be positive and finite"));
            }
        }
        let elastic = LinearElastic {
            density: m.density_kg_m3,
            bulk_modulus: m.bulk_modulus_pa,
            shear_modulus: m.shear_modulus_pa,
        };
        let material = match &m.concrete {
            None => Material::LinearElastic(elastic),
            Some(c) => Material::Concrete(concrete::validate(c, &elastic)?),
        };
        let initial_velocity = file.initial.velocity_m_s;
        if initial_velocity.iter().any(|v| !v.is_finite()) {
            return Err(invalid("[initial] velocity_m_s", initial_velocity, "every component must be finite"));
        }
        let boundaries = file
            .boundary
            .iter()
            .enumerate()
            .map(|(k, b)| validate_boundary(k, b, &lattice))
            .collect::<Result<Vec<_>, _>>()?;
        check_boundary_conflicts(&boundaries, &lattice)?;
        let projectile =
            file.projectile.as_ref().map(|p| projectile::validate(p, &file.contact, &lattice)).transpose()?;
        let collision = projectile::collision_law(&file.contact, &lattice, &material.elastic())?;
        let heterogeneity =
            file.heterogeneity.as_ref().map(|h| heterogeneity::validate(h, lattice.spacing)).transpose()?;
        if let (Some(h), Material::LinearElastic(_)) = (&heterogeneity, &material)
            && h.channel != crate::heterogeneity::Channel::Weights
        {
            return Err(invalid(
                "[heterogeneity] channel",
                h.channel,
                "the strength channel needs a [material.concrete] section (an elastic body has no strength)",
            ));
        }
        if let Some(h) = &heterogeneity
            && packing.angle != 0.0
            && h.field != crate::heterogeneity::FieldType::Homogeneous
        {
            return Err(invalid(
                "[heterogeneity] field",
                h.field,
                "a turned lattice ([block] lattice_angle_deg) carries the homogeneous material only: the fields are drawn on the lattice's cells",
            ));
        }
        let numerics = validate_numerics(&file.numerics)?;
        if numerics.separation == Separation::Stretch && matches!(material, Material::LinearElastic(_)) {
            return Err(invalid(
                "[numerics] separation",
                numerics.separation,
                "\"stretch\" cuts bonds at the crack band's failure strain and needs a [material.concrete] section; use \"never\", or add the section",
            ));
        }
        let symmetry = symmetry::validate(
            &file,
            &lattice,
            &packing,
            projectile.as_ref(),
            heterogeneity.as_ref(),
            &boundaries,
            &numerics,
        )?;
        let name = file.name.clone().unwrap_or_else(|| default_name.to_string());
        Ok(Scene {
            name,
            lattice,
            packing,
            material,
            initial_velocity,
            boundaries,
            projectile,
            collision,
            heterogeneity,
            numerics,
            symmetry,
            file,
        })
    }

    /// The whole body's lattice: the modelled part's unfolded across its mirror planes.
    pub fn whole_lattice(&self) -> Lattice {
        self.lattice.unfolded(self.symmetry)
    }

    /// With mirror planes, each cell of the whole lattice as the image of a modelled particle
    /// (`Lattice::images_in`; the packing is then the lattice, cell k particle k); none without.
    pub fn images(&self) -> Option<Vec<(usize, crate::solver::symmetry::Flip)>> {
        (!self.symmetry.is_none()).then(|| self.lattice.images_in(&self.whole_lattice()))
    }

    /// The heterogeneity field of this scene, if it has one.
    pub fn field(&self) -> Option<crate::heterogeneity::Field> {
        self.heterogeneity.map(|spec| crate::heterogeneity::sample(&spec, &self.lattice))
    }

    /// The particles, weights, initial velocities and constraints the solver starts from, with the
    /// heterogeneity field applied to the masses (and volumes, at constant density) or strengths.
    pub fn setup(&self) -> Setup {
        use crate::heterogeneity::Channel;
        let lattice = &self.lattice;
        let cell_volume = lattice.spacing.powi(3);
        let position = self.packing.positions(lattice);
        let n = position.len();
        let cell: Vec<[usize; 3]> = position.iter().map(|&x| lattice.cell_containing(x)).collect();
        let constraints = (0..n).filter_map(|i| self.constraint_of(i, cell[i])).collect();
        let density = self.material.elastic().density;
        let mut mass = vec![density * cell_volume; n];
        let mut strength_factor = vec![1.0; n];
        if let (Some(spec), Some(field)) = (&self.heterogeneity, self.field()) {
            if matches!(spec.channel, Channel::Weights | Channel::Both) {
                mass.iter_mut().zip(&cell).for_each(|(m, &c)| *m *= field.factor[lattice.index(c)]);
            }
            if matches!(spec.channel, Channel::Strength | Channel::Both) {
                strength_factor = cell.iter().map(|&c| field.factor[lattice.index(c)]).collect();
            }
        }
        Setup {
            body: Body {
                position,
                volume: mass.iter().map(|m| m / density).collect(),
                mass,
                strength_factor,
                velocity: vec![self.initial_velocity; n],
                spacing: lattice.spacing,
                constraints,
            },
            material: self.material,
            numerics: self.numerics,
            projectile: self.projectile.map(|p| p.build(&self.whole_lattice(), &self.material.elastic())),
            collision: self.collision,
            symmetry: self.symmetry,
        }
    }

    fn constraint_of(&self, i: usize, c: [usize; 3]) -> Option<Constraint> {
        let mut out = Constraint { particle: i as u32, mask: [false; 3], velocity: [0.0; 3] };
        for b in &self.boundaries {
            if b.faces.iter().any(|&f| self.lattice.near_face(c, f.axis(), f.is_min(), b.layers)) {
                for a in 0..3 {
                    if b.mask[a] {
                        out.mask[a] = true;
                        out.velocity[a] = b.velocity[a];
                    }
                }
            }
        }
        out.mask.iter().any(|&m| m).then_some(out)
    }
}

fn validate_block(block: &file::BlockFile) -> Result<Lattice, Invalid> {
    let size = block.size_m;
    if size.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(invalid("[block] size_m", size, "every edge length must be positive and finite"));
    }
    if block.origin_m.iter().any(|o| !o.is_finite()) {
        return Err(invalid("[block] origin_m", block.origin_m, "every component must be finite"));
    }
    let (counts, spacing) = match (block.particles, block.spacing_m) {
        (Some(particles), None) => {
            if particles.contains(&0) {
                return Err(invalid("[block] particles", particles, "every count must be at least 1"));
            }
            let spacings = [0, 1, 2].map(|a| size[a] / particles[a] as f64);
            // 1e-9 relative: the lattice must be cubic; this only forgives decimal round-off.
            if spacings.iter().any(|s| (s - spacings[0]).abs() > 1e-9 * spacings[0]) {
                return Err(invalid(
                    "[block] particles",
                    particles,
                    format!(
                        "size_m / particles must give the same spacing on every axis (cubic lattice); got {spacings:?} m"
                    ),
                ));
            }
            (particles.map(|p| p as usize), spacings[0])
        }
        (None, Some(spacing)) => {
            if !(spacing.is_finite() && spacing > 0.0) {
                return Err(invalid("[block] spacing_m", spacing, "must be positive and finite"));
            }
            let exact = size.map(|s| s / spacing);
            let counts = exact.map(|c| c.round());
            // 1e-6 of a cell: decimal round-off, not a partial layer.
            if (0..3).any(|a| counts[a] < 1.0 || (exact[a] - counts[a]).abs() > 1e-6) {
                return Err(invalid(
                    "[block] spacing_m",
                    spacing,
                    format!("must divide every edge of size_m = {size:?} into a whole number of particles"),
                ));
            }
            if counts.iter().product::<f64>() > MAX_PARTICLES as f64 {
                return Err(invalid(
                    "[block] spacing_m",
                    spacing,
                    format!("gives more than {MAX_PARTICLES} particles"),
                ));
            }
            (counts.map(|c| c as usize), spacing)
        }
        _ => {
            let given = match (block.particles, block.spacing_m) {
                (Some(p), Some(s)) => format!("{p:?}, {s:?}"),
                _ => "neither given".to_string(),
            };
            return Err(Invalid {
                key: "[block] particles, spacing_m".into(),
                value: given,
                expected: "give exactly one of particles and spacing_m".into(),
            });
        }
    };
    if counts.iter().product::<usize>() > MAX_PARTICLES {
        return Err(invalid("[block] particles", counts, format!("more than {MAX_PARTICLES} particles")));
    }
    Ok(Lattice { origin: block.origin_m, counts, spacing })
}

/// Half a spacing between neighbours at the least: beyond a quarter spacing of jitter two particles
/// could come closer than that, and their cells would no longer describe their volumes.
const MAX_JITTER_SPACINGS: f64 = 0.25;

fn validate_packing(block: &file::BlockFile) -> Result<Packing, Invalid> {
    let jitter = block.jitter_spacings;
    if !(0.0..=MAX_JITTER_SPACINGS).contains(&jitter) {
        return Err(invalid(
            "[block] jitter_spacings",
            jitter,
            format!(
                "must be within [0, {MAX_JITTER_SPACINGS}] spacings (the largest move off a lattice site per coordinate)"
            ),
        ));
    }
    if jitter == 0.0
        && let Some(seed) = block.jitter_seed
    {
        return Err(invalid("[block] jitter_seed", seed, "moves nothing unless [block] jitter_spacings > 0"));
    }
    let angle = block.lattice_angle_deg.unwrap_or(0.0);
    // Beyond a right angle the square lattice repeats itself.
    if !(angle.is_finite() && angle.abs() <= 90.0) {
        return Err(invalid("[block] lattice_angle_deg", angle, "must be within [-90, 90] degrees"));
    }
    Ok(Packing { jitter, seed: block.jitter_seed.unwrap_or(0), angle: angle.to_radians() })
}

fn validate_boundary(k: usize, b: &file::BoundaryFile, lattice: &Lattice) -> Result<BoundarySet, Invalid> {
    let name = b.name.clone().unwrap_or_else(|| format!("boundary {}", k + 1));
    let key = |field: &str| format!("[[boundary]] #{} ({name}) {field}", k + 1);
    if b.faces.is_empty() {
        return Err(invalid(
            key("faces"),
            &b.faces,
            "name at least one face (x_min, x_max, y_min, y_max, z_min, z_max)",
        ));
    }
    for &face in &b.faces {
        let count = lattice.counts[face.axis()];
        if b.layers == 0 || b.layers as usize > count {
            return Err(invalid(
                key("layers"),
                b.layers,
                format!("must be within [1, {count}], the particles along that axis"),
            ));
        }
    }
    if b.components.is_empty() {
        return Err(invalid(key("components"), &b.components, "name at least one of x, y, z"));
    }
    let mut mask = [false; 3];
    for c in &b.components {
        let a = match c {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        };
        if mask[a] {
            return Err(invalid(key("components"), &b.components, "each component at most once"));
        }
        mask[a] = true;
    }
    if b.velocity_m_s.iter().any(|v| !v.is_finite()) {
        return Err(invalid(key("velocity_m_s"), b.velocity_m_s, "every component must be finite"));
    }
    Ok(BoundarySet { name, faces: b.faces.clone(), layers: b.layers as usize, velocity: b.velocity_m_s, mask })
}

/// Two sets may share particles (an edge of two fixed faces) only if they prescribe the same value.
fn check_boundary_conflicts(sets: &[BoundarySet], lattice: &Lattice) -> Result<(), Invalid> {
    for (k, a) in sets.iter().enumerate() {
        for (l, b) in sets.iter().enumerate().skip(k + 1) {
            for axis in 0..3 {
                if !(a.mask[axis] && b.mask[axis]) || a.velocity[axis] == b.velocity[axis] {
                    continue;
                }
                let shared = (0..lattice.len()).map(|i| lattice.cell(i)).find(|&c| {
                    a.faces.iter().any(|&f| lattice.near_face(c, f.axis(), f.is_min(), a.layers))
                        && b.faces.iter().any(|&f| lattice.near_face(c, f.axis(), f.is_min(), b.layers))
                });
                if let Some(c) = shared {
                    return Err(invalid(
                        format!("[[boundary]] #{} ({}) velocity_m_s", l + 1, b.name),
                        b.velocity,
                        format!(
                            "conflicts with #{} ({}) = {:?} on component {} at lattice cell {c:?}; shared particles need equal values",
                            k + 1,
                            a.name,
                            a.velocity,
                            ["x", "y", "z"][axis]
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

fn validate_numerics(n: &file::NumericsFile) -> Result<Numerics, Invalid> {
    let key = |k: &str| format!("[numerics] {k}");
    // kappa below 0.75 leaves only the 6 face neighbours (support < 1.5 dx); above 2 the pair count
    // (> 250 per particle) buys no accuracy at this order.
    if !(0.75..=2.0).contains(&n.kappa) {
        return Err(invalid(key("kappa"), n.kappa, "must be within [0.75, 2.0] (h = kappa * spacing)"));
    }
    for (k, v) in
        [("viscosity_q1", n.viscosity_q1), ("viscosity_q2", n.viscosity_q2), ("hourglass_alpha", n.hourglass_alpha)]
    {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(key(k), v, "must be zero or positive, and finite"));
        }
    }
    if !(n.dt_safety > 0.0 && n.dt_safety <= 1.0) {
        return Err(invalid(
            key("dt_safety"),
            n.dt_safety,
            "must be within (0, 1] (dt = dt_safety * support / (c + |v|))",
        ));
    }
    if !(n.end_time_s.is_finite() && n.end_time_s > 0.0) {
        return Err(invalid(key("end_time_s"), n.end_time_s, "must be positive and finite"));
    }
    if !(n.reference_update.is_finite() && n.reference_update >= 0.0) {
        return Err(invalid(
            key("reference_update"),
            n.reference_update,
            "must be zero (no update) or a positive, finite number of supports",
        ));
    }
    let output_interval = n.output_interval_s.unwrap_or(n.end_time_s / 100.0);
    if !(output_interval > 0.0 && output_interval <= n.end_time_s) {
        return Err(invalid(key("output_interval_s"), output_interval, "must be within (0, end_time_s]"));
    }
    Ok(Numerics {
        kernel: n.kernel,
        kappa: n.kappa,
        gradient_correction: n.gradient_correction,
        viscosity_q1: n.viscosity_q1,
        viscosity_q2: n.viscosity_q2,
        hourglass_alpha: n.hourglass_alpha,
        dt_safety: n.dt_safety,
        end_time: n.end_time_s,
        output_interval,
        stop: n.stop,
        separation: n.separation,
        reference_update: n.reference_update,
        pair_layout: n.pair_layout,
        comminution: n.comminution,
    })
}
