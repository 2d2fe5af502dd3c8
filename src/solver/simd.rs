//! The vector lanes both passes share: a lane of LANES f64, its whole-vector arithmetic, and whether
//! the CPU has AVX2. `tiles` (the pair sums) and `kinematics::lanes` (the material update) build on
//! it, so that neither depends on the other for its lanes. Code compiled with AVX2 and without gives
//! the same bits (no fused multiply-add), so the detection picks the speed alone.

/// Lanes of a tile or a group of particles: four f64 fill an AVX2 register.
pub const LANES: usize = 4;

pub(crate) type Lane = [f64; LANES];

/// Lane by lane a - b, a * b and a + b: whole-vector operations, which the compiler keeps as such.
/// Shared by the tiles' kernels and `kinematics::lanes`. Written as loops: built from
/// `std::array::from_fn`, they left the lanes' update 12-17 % more instructions (callgrind).
#[inline(always)]
pub(crate) fn minus(a: Lane, b: Lane) -> Lane {
    let mut out = a;
    for (o, b) in out.iter_mut().zip(b) {
        *o -= b;
    }
    out
}

#[inline(always)]
pub(crate) fn times(a: Lane, b: Lane) -> Lane {
    let mut out = a;
    for (o, b) in out.iter_mut().zip(b) {
        *o *= b;
    }
    out
}

#[inline(always)]
pub(crate) fn plus(a: Lane, b: Lane) -> Lane {
    let mut out = a;
    for (o, b) in out.iter_mut().zip(b) {
        *o += b;
    }
    out
}

#[cfg(target_arch = "x86_64")]
pub(crate) fn avx2_available() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) fn avx2_available() -> bool {
    false
}
