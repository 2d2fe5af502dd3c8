//! Total-Lagrangian SPH for solids, after LAMMPS SMD's TLSPH (docs/MODEL.md §1-6): reference
//! neighbour lists, kernel data and corrected-gradient shape matrices computed once per reference
//! configuration (at the start, and again where `reference_update` fires), the deformation gradient
//! and its rate, polar decomposition, an unrotated stress update (linear elastic, or the concrete of
//! `material::concrete`: HJC plus crack band), first Piola-Kirchhoff pair forces, artificial viscosity,
//! Ganzenmüller hourglass control, bond separation, and velocity-Verlet integration with an energy
//! ledger and the material's energy partition (`energy`).
//!
//! A rigid projectile (`projectile`) strikes the body through penalty contact; it translates only.
//! Loose particles (deleted, or with a broken bond) touch each other and the body (`collision`).
//! Does not read files or know about campaigns (`scene` builds its `Setup`). Known approximations:
//! hypoelastic (rate) stress, so large-strain cycles are not exactly path-independent; the hourglass
//! force is not derived from a potential, so its work is booked in the ledger rather than conserved.

pub mod body;
pub mod collision;
pub mod comminuted;
pub mod energy;
pub mod forces;
pub mod kernel;
pub mod kinematics;
pub mod layout;
pub mod material;
pub mod neighbours;
pub mod projectile;
pub mod reference;
pub mod simd;
pub mod simulation;
pub mod summary;
pub mod symmetry;
pub mod tensor;
pub mod tiles;

pub use body::{Body, Comminution, Constraint, Numerics, Separation, Setup, StopRule};
pub use collision::CollisionLaw;
pub use energy::EnergyLedger;
pub use kernel::{Kernel, KernelKind};
pub use layout::{PairLayout, PairLayoutChoice};
pub use material::concrete::{self, Concrete};
pub use material::{LinearElastic, Material};
pub use projectile::{ContactLaw, Nose, Projectile, ProjectileShape};
pub use simulation::{BodyView, SetupError, Simulation};
pub use summary::{ComminutedZoneSummary, Conversions, Deletions, PhaseTimes, RunSummary, StopReason};
pub use symmetry::Symmetry;
