//! `[block] symmetry_planes`: the mirror planes a scene may be cut at, and the refusals of every
//! scene whose whole body would not be the mirror image of the part modelled (docs/MODEL.md §8).

use super::file::{Axis, SceneFile};
use super::projectile::ProjectileSpec;
use super::{BoundarySet, Invalid, Lattice, Packing, invalid};
use crate::heterogeneity::{FieldSpec, FieldType};
use crate::solver::{Numerics, Symmetry};

const KEY: &str = "[block] symmetry_planes";

/// The scene's planes, or why the scene is not symmetric about them.
pub(super) fn validate(
    file: &SceneFile,
    lattice: &Lattice,
    packing: &Packing,
    projectile: Option<&ProjectileSpec>,
    heterogeneity: Option<&FieldSpec>,
    boundaries: &[BoundarySet],
    numerics: &Numerics,
) -> Result<Symmetry, Invalid> {
    let planes = &file.block.symmetry_planes;
    let mut symmetry = Symmetry::NONE;
    for plane in planes {
        let on = match plane {
            Axis::X => &mut symmetry.x,
            Axis::Y => &mut symmetry.y,
            Axis::Z => {
                return Err(invalid(KEY, planes, "the planes contain the impact axis (z): name x, y or both"));
            }
        };
        if *on {
            return Err(invalid(KEY, planes, "each plane at most once"));
        }
        *on = true;
    }
    if symmetry.is_none() {
        return Ok(symmetry);
    }
    for a in symmetry.axes() {
        let name = ["x", "y"][a];
        if lattice.origin[a] != 0.0 {
            return Err(invalid(
                "[block] origin_m",
                lattice.origin,
                format!("the symmetry plane {name} = 0 is the block's {name}_min face: origin_m[{a}] must be 0"),
            ));
        }
        if let Some(b) = boundaries.iter().find(|b| b.faces.iter().any(|f| f.axis() == a && f.is_min())) {
            return Err(invalid(
                format!("[[boundary]] ({}) faces", b.name),
                &b.faces,
                format!(
                    "{name}_min lies on the symmetry plane {name} = 0, where the body goes on in its mirror image; hold the other faces only"
                ),
            ));
        }
    }
    if packing.jitter != 0.0 {
        return Err(invalid(
            "[block] jitter_spacings",
            packing.jitter,
            "a jittered packing is not symmetric about the symmetry planes: use 0, or model the whole block",
        ));
    }
    if packing.angle != 0.0 {
        return Err(invalid(
            "[block] lattice_angle_deg",
            packing.angle.to_degrees(),
            "a turned lattice is not symmetric about the symmetry planes: use 0, or model the whole block",
        ));
    }
    if let Some(h) = heterogeneity
        && h.field != FieldType::Homogeneous
    {
        return Err(invalid(
            "[heterogeneity] field",
            h.field,
            "a random field is not symmetric about the symmetry planes: use \"homogeneous\", or model the whole block",
        ));
    }
    if let Some(p) = projectile {
        if let Some(a) = symmetry.axes().find(|&a| p.aim_offset[a] != 0.0) {
            return Err(invalid(
                "[projectile] aim_offset_m",
                p.aim_offset,
                format!("the rod's axis must lie in the symmetry plane {} = 0: offset {a} must be 0", ["x", "y"][a]),
            ));
        }
        // The obliquity turns the rod in the x-z plane, across the plane x = 0.
        if symmetry.x && p.obliquity_rad != 0.0 {
            return Err(invalid(
                "[projectile] obliquity_deg",
                p.obliquity_rad.to_degrees(),
                "an oblique rod crosses the symmetry plane x = 0: use 0, or the plane y alone",
            ));
        }
    }
    if numerics.reference_update != 0.0 {
        return Err(invalid(
            "[numerics] reference_update",
            numerics.reference_update,
            "must be 0 with symmetry planes: the reference update does not rebuild the mirror's ghosts",
        ));
    }
    Ok(symmetry)
}
