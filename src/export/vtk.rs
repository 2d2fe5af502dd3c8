//! ParaView output, hand-written VTK XML: the particles of a frame as `.vtp` PolyData with one vertex
//! per particle, the projectile's surface as a triangle mesh in its own `.vtp`, and `.pvd` collections
//! that give each frame its physical time in seconds. Arrays are binary, base64 inline (a UInt64 byte
//! count, then the little-endian values), in Float32: a third of the size of ASCII and enough for
//! pictures (positions to 1e-7 relative). Does not decide when frames are taken (`run::frames`).

use crate::solver::summary::ProjectileSample;
use crate::solver::symmetry::Flip;
use crate::solver::tensor::{Mat3, Vec3};
use crate::solver::{BodyView, ProjectileShape, Simulation};
use base64::Engine;
use std::fmt::Write;

/// Segments around the projectile's axis in its surface mesh.
pub const PROJECTILE_SEGMENTS: usize = 32;
/// Rings along the nose of the projectile's surface mesh (the shank needs none: it is straight).
pub const NOSE_RINGS: usize = 16;

/// One point array: a name (unit suffix), components per point and the values, point after point.
pub struct PointArray {
    pub name: &'static str,
    pub components: usize,
    pub values: Vec<f32>,
}

/// Pressure p = -tr(sigma) / 3 (Pa, compression positive) of a tension-positive stress.
pub fn pressure(stress: &Mat3) -> f64 {
    -stress.trace() / 3.0
}

/// Von Mises equivalent stress sqrt(3/2 s:s) (Pa), s the deviator.
pub fn von_mises(stress: &Mat3) -> f64 {
    let s = stress.deviator();
    (1.5 * s.contract(&s)).sqrt()
}

fn vectors(values: impl Iterator<Item = Vec3>) -> Vec<f32> {
    values.flat_map(|v| v.map(|c| c as f32)).collect()
}

/// The point arrays of the particles: velocity, displacement from the reference position, damage,
/// mass, mass factor (mass over `nominal_mass_kg`, the lattice mass density * spacing^3), pressure,
/// von Mises stress, and whether the particle is still part of the body.
pub fn particle_arrays(body: &BodyView, nominal_mass_kg: f64) -> Vec<PointArray> {
    let displacement =
        body.position.iter().zip(&body.reference_position).map(|(x, x0)| [0, 1, 2].map(|a| x[a] - x0[a]));
    let scalar = |name, values: Vec<f32>| PointArray { name, components: 1, values };
    let flag = |flags: &[bool]| flags.iter().map(|&a| if a { 1.0 } else { 0.0 }).collect();
    vec![
        PointArray { name: "velocity_m_s", components: 3, values: vectors(body.velocity.iter().copied()) },
        PointArray { name: "displacement_m", components: 3, values: vectors(displacement) },
        scalar("damage_1", body.damage.iter().map(|&d| d as f32).collect()),
        scalar("mass_kg", body.mass.iter().map(|&m| m as f32).collect()),
        scalar("mass_factor_1", body.mass.iter().map(|&m| (m / nominal_mass_kg) as f32).collect()),
        scalar("pressure_pa", body.stress.iter().map(|s| pressure(s) as f32).collect()),
        scalar("von_mises_stress_pa", body.stress.iter().map(|s| von_mises(s) as f32).collect()),
        scalar("active_1", flag(&body.active)),
        scalar("comminuted_1", flag(&body.comminuted)),
    ]
}

/// A base64 block of a UInt64 byte count followed by the little-endian 4-byte values.
fn binary(values: impl ExactSizeIterator<Item = [u8; 4]>) -> String {
    let mut bytes = Vec::with_capacity(8 + 4 * values.len());
    bytes.extend_from_slice(&(4 * values.len() as u64).to_le_bytes());
    values.for_each(|v| bytes.extend_from_slice(&v));
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn float_array(out: &mut String, name: &str, components: usize, values: &[f32]) {
    let _ = writeln!(
        out,
        "<DataArray type=\"Float32\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"binary\">{}</DataArray>",
        binary(values.iter().map(|v| v.to_le_bytes()))
    );
}

fn int_array(out: &mut String, name: &str, values: &[i32]) {
    let _ = writeln!(
        out,
        "<DataArray type=\"Int32\" Name=\"{name}\" format=\"binary\">{}</DataArray>",
        binary(values.iter().map(|v| v.to_le_bytes()))
    );
}

/// A PolyData file of `points` with point arrays and either one vertex per point (`cells` None) or
/// the given triangles; `time_s` goes in the field data as TimeValue.
fn polydata(points: &[Vec3], arrays: &[PointArray], triangles: Option<&[[i32; 3]]>, time_s: f64) -> String {
    let n = points.len();
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n",
    );
    let _ = writeln!(
        out,
        "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time_s:e}</DataArray></FieldData>"
    );
    let (verts, polys) = match triangles {
        None => (n, 0),
        Some(t) => (0, t.len()),
    };
    let _ = writeln!(
        out,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{verts}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{polys}\">"
    );
    out += "<PointData>\n";
    for a in arrays {
        debug_assert_eq!(a.values.len(), a.components * n, "{}", a.name);
        float_array(&mut out, a.name, a.components, &a.values);
    }
    out += "</PointData>\n<Points>\n";
    float_array(&mut out, "Points", 3, &vectors(points.iter().copied()));
    out += "</Points>\n";
    match triangles {
        None => {
            out += "<Verts>\n";
            int_array(&mut out, "connectivity", &(0..n as i32).collect::<Vec<_>>());
            int_array(&mut out, "offsets", &(1..=n as i32).collect::<Vec<_>>());
            out += "</Verts>\n";
        }
        Some(t) => {
            out += "<Polys>\n";
            int_array(&mut out, "connectivity", &t.iter().flatten().copied().collect::<Vec<_>>());
            int_array(&mut out, "offsets", &(1..=t.len() as i32).map(|k| 3 * k).collect::<Vec<_>>());
            out += "</Polys>\n";
        }
    }
    out += "</Piece>\n</PolyData>\n</VTKFile>\n";
    out
}

/// The particles of `sim` now, as a `.vtp` text.
/// With `images` (`Scene::images`), the whole body a model cut at mirror planes stands for.
pub fn particles_vtp(sim: &Simulation, images: Option<&[(usize, Flip)]>, nominal_mass_kg: f64) -> String {
    let body = sim.whole_body(images);
    polydata(&body.position, &particle_arrays(&body, nominal_mass_kg), None, sim.time())
}

/// Two unit vectors that complete `axis` to a right-handed frame.
fn perpendiculars(axis: Vec3) -> (Vec3, Vec3) {
    let helper = if axis[0].abs() < 0.9 { [1.0, 0.0, 0.0] } else { [0.0, 1.0, 0.0] };
    let cross = |a: Vec3, b: Vec3| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let e1 = cross(axis, helper);
    let len = (e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]).sqrt();
    let e1 = e1.map(|c| c / len);
    (e1, cross(axis, e1))
}

/// The projectile's surface as a closed triangle mesh: rings of the profile radius along the axis
/// (the nose subdivided, the shank one band), a point on the axis at the tip (ogive) or a flat disc
/// there, and a disc at the rear. Returns the points and the triangles.
pub fn projectile_mesh(shape: &ProjectileShape, tip: Vec3, axis: Vec3) -> (Vec<Vec3>, Vec<[i32; 3]>) {
    let nose = shape.nose_length();
    let mut stations: Vec<f64> =
        if nose > 0.0 { (1..=NOSE_RINGS).map(|k| nose * k as f64 / NOSE_RINGS as f64).collect() } else { vec![0.0] };
    if shape.length > nose {
        stations.push(shape.length);
    }
    let (e1, e2) = perpendiculars(axis);
    let at = |s: f64, rho: f64, theta: f64| {
        let (sin, cos) = theta.sin_cos();
        [0, 1, 2].map(|a| tip[a] - s * axis[a] + rho * (cos * e1[a] + sin * e2[a]))
    };
    let m = PROJECTILE_SEGMENTS;
    let mut points = vec![tip]; // 0: the tip on the axis (the centre of a flat face)
    for &s in &stations {
        let rho = shape.profile_radius(s);
        points.extend((0..m).map(|k| at(s, rho, std::f64::consts::TAU * k as f64 / m as f64)));
    }
    let rear = points.len() as i32;
    points.push(at(shape.length, 0.0, 0.0));
    let ring = |r: usize, k: usize| (1 + r * m + k % m) as i32;
    let mut triangles = Vec::new();
    for k in 0..m {
        // Counter-clockwise seen from outside, so that the normals point out.
        triangles.push([0, ring(0, k), ring(0, k + 1)]);
        for r in 0..stations.len() - 1 {
            triangles.push([ring(r, k), ring(r + 1, k + 1), ring(r, k + 1)]);
            triangles.push([ring(r, k), ring(r + 1, k), ring(r + 1, k + 1)]);
        }
        let last = stations.len() - 1;
        triangles.push([rear, ring(last, k + 1), ring(last, k)]);
    }
    (points, triangles)
}

/// The projectile at a frame as a `.vtp` text: its surface mesh with its velocity and contact force
/// on every point.
pub fn projectile_vtp(shape: &ProjectileShape, axis: Vec3, state: &ProjectileSample, time_s: f64) -> String {
    let (points, triangles) = projectile_mesh(shape, state.tip_m, axis);
    let n = points.len();
    let repeated = |v: Vec3| vectors(std::iter::repeat_n(v, n));
    let arrays = [
        PointArray { name: "velocity_m_s", components: 3, values: repeated(state.velocity_m_s) },
        PointArray { name: "contact_force_n", components: 3, values: repeated(state.contact_force_n) },
    ];
    polydata(&points, &arrays, Some(&triangles), time_s)
}

/// A `.pvd` collection: each dataset's physical time (s) and file, relative to the collection.
pub fn collection(frames: &[(f64, String)]) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for (time_s, file) in frames {
        let _ = writeln!(out, "<DataSet timestep=\"{time_s:e}\" part=\"0\" file=\"{file}\"/>");
    }
    out += "</Collection>\n</VTKFile>\n";
    out
}
