//! A job's memory, estimated before it runs from its particle and pair counts, and the budget it
//! must fit: `--memory`, else the machine's (or its Slurm allocation's cgroup) memory.

use crate::scene::Scene;

/// Peak resident bytes a particle and a directed pair: the least-squares fit to the peak RSS of
/// `heterosph simulate` on the paper target (81,000 particles, 2 us; `/usr/bin/time -f %M`,
/// 2026-12-18) at kappa 0.8, 1.2, 1.6 and 2.0 (18 to 250 partners a particle): 241, 438, 857 and
/// 1413 MiB, each within 3 % of the fit. A reference update holds the old and the new pairs for a
/// moment, up to one more pair's share.
const BYTES_PER_PARTICLE: f64 = 1914.0;
const BYTES_PER_PAIR: f64 = 65.0;

/// The comminuted zone's allowance a particle: its current-configuration pairs (within 2 h 2^(1/3)
/// plus a skin, about 200 partners) for the particles it holds. Measured on the Hanchak slab at
/// 12.7 mm and 434 m/s, whose zone ends with 988 comminuted and 2248 border particles (10 % of the
/// body): 198.2 MiB peak against 178.5 MiB for the same scene before the zone (fa5e515; `/usr/bin/time
/// -f %M`, 2026-12-25), 644 bytes over its 32,256 particles.
const ZONE_BYTES_PER_PARTICLE: f64 = 644.0;

/// What a job is expected to need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The particles modelled and the ghosts of its mirror planes.
    pub particles: usize,
    /// Directed pairs, as if every particle had an interior particle's partners (an upper bound).
    pub pairs: usize,
    pub bytes: f64,
}

impl std::fmt::Display for Estimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "about {} ({} particles, {} pairs)", human(self.bytes), self.particles, self.pairs)
    }
}

pub fn estimate(scene: &Scene) -> Estimate {
    let particles = scene.lattice.len() + ghosts(scene);
    let pairs = particles.saturating_mul(partners(scene.numerics.kappa));
    let per_particle = BYTES_PER_PARTICLE + ZONE_BYTES_PER_PARTICLE;
    Estimate { particles, pairs, bytes: per_particle * particles as f64 + BYTES_PER_PAIR * pairs as f64 }
}

/// The ghosts of a scene's mirror planes (docs/MODEL.md §8): for each reflection, the lattice's
/// layers within the ghosts' band of the planes it reflects about (the nearest layer half a spacing
/// off a plane) times the full extent along the other axes. Every array a particle has, a ghost has.
pub fn ghosts(scene: &Scene) -> usize {
    let l = &scene.lattice;
    let band = crate::solver::comminuted::mirror_reach(2.0 * scene.numerics.kappa * l.spacing) - 0.5 * l.spacing;
    let layers = |a: usize| ((band / l.spacing - 0.5).ceil().max(0.0) as usize).min(l.counts[a]);
    scene
        .symmetry
        .reflections()
        .iter()
        .skip(1)
        .map(|flip| (0..3).map(|a| if flip.0[a] < 0.0 { layers(a) } else { l.counts[a] }).product::<usize>())
        .sum()
}

/// The lattice sites within the support 2 kappa (in spacings) of an interior particle, itself not
/// counted: its partners.
fn partners(kappa: f64) -> usize {
    let support = 2.0 * kappa;
    let reach = support.ceil() as i64;
    let mut count = 0;
    for i in -reach..=reach {
        for j in -reach..=reach {
            for k in -reach..=reach {
                let r2 = (i * i + j * j + k * k) as f64;
                if r2 > 0.0 && r2 < support * support {
                    count += 1;
                }
            }
        }
    }
    count
}

/// The memory a job may use (bytes) and where that number comes from.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    pub bytes: f64,
    pub source: String,
}

/// `--memory` when given; else the smaller of the machine's MemTotal and the cgroup's memory.max (a
/// Slurm allocation); `None` where neither can be read.
pub fn budget(given: Option<u64>) -> Option<Budget> {
    if let Some(bytes) = given {
        return Some(Budget { bytes: bytes as f64, source: "--memory".into() });
    }
    let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|text| {
        let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
        let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(Budget { bytes: kib * 1024.0, source: "the machine's MemTotal".into() })
    });
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|t| t.trim().parse::<f64>().ok())
        .map(|bytes| Budget { bytes, source: "the cgroup's memory.max".into() });
    match (total, cgroup) {
        (Some(t), Some(c)) => Some(if c.bytes < t.bytes { c } else { t }),
        (t, c) => t.or(c),
    }
}

/// A job estimated above the memory it may use.
#[derive(Debug, thiserror::Error)]
#[error(
    "{job} needs {estimate}, more than the {} that {} allows; use a coarser [block] spacing_m, \
     a smaller [numerics] kappa, or a larger --memory on a machine that has it",
    human(budget.bytes),
    budget.source
)]
pub struct TooLarge {
    pub job: String,
    pub estimate: Estimate,
    pub budget: Budget,
}

/// Refuses, naming the job and both numbers, a job whose estimate exceeds the budget.
pub fn check(job: &str, estimate: &Estimate, budget: Option<&Budget>) -> Result<(), TooLarge> {
    match budget {
        Some(b) if estimate.bytes > b.bytes => {
            Err(TooLarge { job: job.to_string(), estimate: *estimate, budget: b.clone() })
        }
        _ => Ok(()),
    }
}

/// A size as `--memory` takes it: bytes, or a number with K, M, G or T (powers of 1024).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (number, scale) = match t.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => {
            let power = match c.to_ascii_uppercase() {
                'K' => 1,
                'M' => 2,
                'G' => 3,
                'T' => 4,
                _ => return Err(format!("{text:?}: the unit must be K, M, G or T (powers of 1024)")),
            };
            (&t[..i], 1024f64.powi(power))
        }
        _ => (t, 1.0),
    };
    match number.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok((v * scale) as u64),
        _ => Err(format!("{text:?}: expected a positive size such as 16G, 512M or a number of bytes")),
    }
}

/// Bytes in the decimal units `ls -h`'s readers expect: "448 MB", "77.8 GB".
pub fn human(bytes: f64) -> String {
    let (value, unit) = if bytes >= 1e9 {
        (bytes / 1e9, "GB")
    } else if bytes >= 1e6 {
        (bytes / 1e6, "MB")
    } else {
        (bytes / 1e3, "kB")
    };
    if value >= 100.0 { format!("{value:.0} {unit}") } else { format!("{value:.1} {unit}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_interior_particle_has_the_sites_of_its_support_as_partners() {
        // kappa 0.75: support 1.5 spacings holds the 6 face and 12 edge neighbours (|o| = 1, 1.41), not
        // the 8 corners (1.73). kappa 1.2: support 2.4 adds the corners, the 6 at 2, the 24 at 2.24,
        // but not the 24 at 2.45 (18 + 8 + 6 + 24 = 56).
        assert_eq!(partners(0.75), 18);
        assert_eq!(partners(1.2), 56);
    }

    #[test]
    fn sizes_parse_in_powers_of_1024_and_bad_ones_are_named() {
        assert_eq!(parse_size("512M"), Ok(512 << 20));
        assert_eq!(parse_size("1.5g"), Ok(3 << 29));
        assert_eq!(parse_size("4096"), Ok(4096));
        for bad in ["", "G", "-2G", "3X", "nanG"] {
            assert!(parse_size(bad).is_err(), "{bad:?} accepted");
        }
    }
}
