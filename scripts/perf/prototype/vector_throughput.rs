//! What one core of this machine can do, for docs/PERFORMANCE.md ("Known bounds"):
//! the clock, from a chain of dependent integer adds (one a cycle), and the vector floating-point
//! rate, from 14 independent chains of 4-wide (AVX2) and 8-wide (AVX-512) adds and multiplies, as
//! many as the pipelines hold. Built and run by `scripts/perf/vector-throughput.sh`. x86-64 only.
use std::arch::asm;
use std::time::Instant;

const ROUNDS: usize = 4;

/// Dependent adds a second (the clock, in GHz, when each takes one cycle).
fn clock() -> f64 {
    let total: u64 = 1_000_000_000;
    let start = Instant::now();
    let mut x: u64 = 0;
    // SAFETY: register arithmetic only.
    unsafe {
        asm!("2:", "add {x}, 1", "add {x}, 1", "add {x}, 1", "add {x}, 1",
             "add {x}, 1", "add {x}, 1", "add {x}, 1", "add {x}, 1",
             "sub {n}, 8", "jnz 2b", x = inout(reg) x, n = inout(reg) total => _);
    }
    assert_eq!(x, total);
    total as f64 / start.elapsed().as_secs_f64() / 1e9
}

macro_rules! vector_rate {
    ($name:ident, $feature:literal, $r:literal) => {
        /// Vector add and multiply instructions a second, in G.
        #[target_feature(enable = $feature)]
        unsafe fn $name() -> f64 {
            let iterations: u64 = 200_000_000;
            let start = Instant::now();
            // SAFETY: register arithmetic only; the caller checked the feature.
            unsafe {
                // Every register zeroed first (vzeroall clears ymm0-15 and zmm0-15): a leftover NaN or
                // subnormal would slow the chains.
                asm!("vzeroall",
                     "2:",
                     concat!("vaddpd ", $r, "2, ", $r, "2, ", $r, "0"), concat!("vaddpd ", $r, "3, ", $r, "3, ", $r, "0"),
                     concat!("vaddpd ", $r, "4, ", $r, "4, ", $r, "0"), concat!("vaddpd ", $r, "5, ", $r, "5, ", $r, "0"),
                     concat!("vaddpd ", $r, "6, ", $r, "6, ", $r, "0"), concat!("vaddpd ", $r, "7, ", $r, "7, ", $r, "0"),
                     concat!("vaddpd ", $r, "8, ", $r, "8, ", $r, "0"), concat!("vaddpd ", $r, "9, ", $r, "9, ", $r, "0"),
                     concat!("vmulpd ", $r, "10, ", $r, "10, ", $r, "1"), concat!("vmulpd ", $r, "11, ", $r, "11, ", $r, "1"),
                     concat!("vmulpd ", $r, "12, ", $r, "12, ", $r, "1"), concat!("vmulpd ", $r, "13, ", $r, "13, ", $r, "1"),
                     concat!("vmulpd ", $r, "14, ", $r, "14, ", $r, "1"), concat!("vmulpd ", $r, "15, ", $r, "15, ", $r, "1"),
                     "sub {n}, 1", "jnz 2b", n = inout(reg) iterations => _,
                     out("xmm0") _, out("xmm1") _, out("xmm2") _, out("xmm3") _, out("xmm4") _, out("xmm5") _,
                     out("xmm6") _, out("xmm7") _, out("xmm8") _, out("xmm9") _, out("xmm10") _, out("xmm11") _,
                     out("xmm12") _, out("xmm13") _, out("xmm14") _, out("xmm15") _);
            }
            14.0 * iterations as f64 / start.elapsed().as_secs_f64() / 1e9
        }
    };
}

vector_rate!(avx2_rate, "avx2", "ymm");
vector_rate!(avx512_rate, "avx512f", "zmm");

fn main() {
    for round in 1..=ROUNDS {
        let ghz = clock();
        print!("round {round}: clock {ghz:.2} GHz");
        if is_x86_feature_detected!("avx2") {
            // SAFETY: AVX2 found.
            let g = unsafe { avx2_rate() };
            print!("; AVX2 {g:.2} G ops/s ({:.1} G flop/s, {:.2} a cycle)", 4.0 * g, g / ghz);
        }
        if is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F found.
            let g = unsafe { avx512_rate() };
            print!("; AVX-512 {g:.2} G ops/s ({:.1} G flop/s, {:.2} a cycle)", 8.0 * g, g / ghz);
        }
        println!();
    }
}
