//! The pairs of both passes in vector lanes: pass 2's forces here, pass 1's sums of F and its rate in
//! `gradient`. Each particle of a lattice body sits at a site; the lattice is
//! cut into LANES slabs across its longest axis, and tile t holds the particles at the same place t
//! of every slab, one lane each. Tiles number a slab's sites as a box, so a geometric offset is one
//! tile difference d everywhere: the pairs of a tile's lanes at one offset all
//! lie between tile t and tile t + d, one slot. Each lane then reads its partner from one tile, as
//! aligned vector loads, where pair by pair each partner was a scattered load (docs/PERFORMANCE.md).
//! A pair that crosses from one slab into the next is a cross pair and is taken one by one.
//!
//! Each pair force is the one of `forces::pair_force`, operation for operation (both orders of a
//! pair give the same force with the sign flipped, bit for bit); only the order in which a particle's
//! pair forces are summed differs from the row-by-row scatter. That order is fixed by the body alone
//! (tile blocks, then the cross pairs in row order), whatever the thread count or the vector width
//! of the machine. Pass 1's order is given in `gradient`.

use super::forces::{
    ForceConstants, ForceInputs, HOURGLASS_ERROR_FLOOR, PLASTIC_HOURGLASS_STRAIN, PairForce, ParticleForce, Separation,
    VISCOUS_RATE_LIMIT, for_each_window, pair_force,
};
use super::kinematics::GradientSums;
use super::reference::ReferencePairs;
use super::simd::{LANES, Lane, avx2_available};
use super::tensor::Vec3;
use rayon::prelude::*;

mod gradient;

use gradient::MotionState;

/// Below this many tiles a run is too short for the lanes to pay (and the scatter's blocks serve).
const MIN_RUN: usize = 1024;

/// The slots must be filled at least this well, or the body is no lattice and the lanes would
/// compute mostly empty pairs.
const MIN_FILL: f64 = 0.5;

/// No lane's pair in this slot.
const NO_PAIR: u32 = u32::MAX;

/// The state of a tile's particles that pass 2 reads, lane by lane.
#[derive(Clone, Copy, Debug, Default)]
struct TileState {
    position: [Lane; 3],
    velocity: [Lane; 3],
    reference: [Lane; 3],
    deformation_gradient: [Lane; 9],
    pk1_corrected: [Lane; 9],
    undamaged: Lane,
    plastic_strain: Lane,
    volume: Lane,
    mass: Lane,
}

/// A tile's pairs in one slot: their reference data.
#[derive(Clone, Copy, Debug, Default)]
struct SlotPairs {
    dw_over_r: Lane,
    r0: Lane,
    hourglass_weight: Lane,
}

/// The forces a tile's particles sum: total, viscous and hourglass parts, component by component.
type TileSums = [Lane; 9];

#[derive(Clone, Debug)]
pub struct PairTiles {
    /// Tiles (each LANES particles or empty sites).
    run: usize,
    /// The particle in each lane of each tile (NO_PAIR: an empty site), and each particle's (tile, lane).
    particle_at: Vec<[u32; LANES]>,
    tile_of: Vec<(u32, u8)>,
    /// Slot s pairs tile t with tile t + offset[s]; ascending.
    offset: Vec<usize>,
    /// Tile t's slot s at t * slots + s.
    slots: Vec<SlotPairs>,
    /// The slots' bond weights, 0 where a lane has no pair, as `slots`: apart from the constant
    /// reference data, so that gathering them each step writes only them.
    bond: Vec<Lane>,
    /// Where each lane's bond weight sits in the row of the lane's particle (NO_PAIR: the lane has no
    /// pair), as `slots`. The rows of a pair hold the same weight, bit for bit (the bond updates
    /// compute it from the pair's symmetric data), so this is the weight the scatter reads from the
    /// upper row; one row a lane keeps the reads together.
    bond_at: Vec<[u32; LANES]>,
    /// Upper pairs (i, row position) from one slab into another, in row order, and their forces.
    cross: Vec<(u32, u32)>,
    cross_force: Vec<PairForce>,
    state: Vec<TileState>,
    sums: Vec<TileSums>,
    /// Pass 1's reads of each tile (`gradient`).
    motion: Vec<MotionState>,
    /// Each tile's reference volumes (0 at empty sites), a compact copy of `state`'s for pass 1's
    /// weight refresh, which reads them from the partner tile of every slot (`gradient`).
    volume: Vec<Lane>,
    /// Pass 1's sums, lane-major: lane l of tile t at l * run + t.
    gradient: Vec<GradientSums>,
    /// Each tile's pair weights for pass 1, both halves of its rows (`gradient`), and whether its
    /// bonds changed since they were computed.
    weight: Vec<Lane>,
    weights_stale: Vec<bool>,
    /// Per particle, the row positions of its partners in other lanes (both halves of the row):
    /// particle i's at `cross_row[cross_start[i]..cross_start[i + 1]]`.
    cross_start: Vec<u32>,
    cross_row: Vec<u32>,
    /// Tiles per block of the deterministic scatter, and how many blocks beyond its own a block's
    /// pairs reach.
    block: usize,
    reach: usize,
}

impl PairTiles {
    /// The tiles of a body whose particles round to distinct sites of the lattice of `spacing` and
    /// whose pairs fill the slots well; otherwise why not (`layout::choose` reports it).
    pub fn build(pairs: &ReferencePairs, spacing: f64, mass: &[f64], volume: &[f64]) -> Result<PairTiles, String> {
        let n = mass.len();
        let x = pairs.reference();
        let lowest = [0, 1, 2].map(|a| x.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min));
        let mut sites = Vec::with_capacity(n);
        for p in x {
            let c = [0, 1, 2].map(|a| (p[a] - lowest[a]) / spacing);
            if c.iter().any(|c| !c.is_finite() || *c > 1e7) {
                return Err("a position lies beyond 1e7 spacings of the lattice".into());
            }
            sites.push(c.map(|c| c.round() as usize));
        }
        let dims = [0, 1, 2].map(|a| sites.iter().map(|c| c[a]).max().unwrap_or(0) + 1);
        // Slabs across the longest axis. Within a slab, tiles follow the particles' own fastest axis
        // (the state is gathered each step in runs along it), then the shorter of the two other
        // extents: the largest tile offset of a pair is about two rows of it.
        let split = (0..3).max_by_key(|&a| dims[a]).unwrap_or(0);
        let width = dims[split].div_ceil(LANES);
        let index_fast =
            (0..3).max_by_key(|&a| sites.windows(2).filter(|w| w[1][a] == w[0][a] + 1).count()).unwrap_or(0);
        let others: Vec<usize> = (0..3).filter(|&a| a != split).collect();
        let fast = if index_fast != split {
            index_fast
        } else if dims[others[0]] <= dims[others[1]] {
            others[0]
        } else {
            others[1]
        };
        let other = others.iter().copied().find(|&a| a != fast).unwrap_or(fast);
        let extent = [dims[fast], dims[other], width];
        let (mid, slow) = if extent[1] <= extent[2] { (1, 2) } else { (2, 1) };
        // Too few tiles to pay, or a box of sites far emptier than the body (no lattice).
        let run = extent
            .iter()
            .try_fold(1usize, |a, &b| a.checked_mul(b))
            .ok_or_else(|| "the box of sites overflows".to_string())?;
        if run < MIN_RUN {
            return Err(format!("{run} tiles, under the {MIN_RUN} that pay"));
        }
        if run > 4 * n {
            return Err(format!("{run} tiles for {n} particles: no lattice"));
        }
        if run.max(n) > u32::MAX as usize {
            return Err("too many tiles or particles for 32-bit indices".into());
        }
        let place = |c: [usize; 3]| {
            let k = [c[fast], c[other], c[split] % width];
            (k[0] + extent[0] * (k[mid] + extent[mid] * k[slow]), c[split] / width)
        };
        let mut particle_at = vec![[NO_PAIR; LANES]; run];
        let mut tile_of = Vec::with_capacity(n);
        for (i, &c) in sites.iter().enumerate() {
            let (t, l) = place(c);
            if particle_at[t][l] != NO_PAIR {
                return Err("two particles round to one lattice site".into());
            }
            particle_at[t][l] = i as u32;
            tile_of.push((t as u32, l as u8));
        }
        // The slots: the tile offsets of the pairs within a slab.
        let lane_pair = |i: usize, j: usize| {
            let ((ti, li), (tj, lj)) = (tile_of[i], tile_of[j]);
            (li == lj).then_some((ti.min(tj) as usize, li as usize, ti.abs_diff(tj) as usize))
        };
        let mut offset = Vec::new();
        let mut in_lane = 0usize;
        for i in 0..n {
            let row = pairs.of(i);
            for &j in &row.partner[pairs.upper_start(i)..] {
                if let Some((_, _, d)) = lane_pair(i, j as usize) {
                    offset.push(d);
                    in_lane += 1;
                }
            }
            offset.sort_unstable();
            offset.dedup();
        }
        let slot_count = offset.len();
        if slot_count == 0 || (in_lane as f64) < MIN_FILL * (slot_count * run * LANES) as f64 {
            return Err(format!("the pairs fill under {} % of the slots: no lattice", 100.0 * MIN_FILL));
        }
        let mut slots = vec![SlotPairs::default(); run * slot_count];
        let mut bond_at = vec![[NO_PAIR; LANES]; run * slot_count];
        let mut cross = Vec::new();
        for (i, &(tile_i, _)) in tile_of.iter().enumerate() {
            let row = pairs.of(i);
            for k in pairs.upper_start(i)..row.len() {
                let Some((t, l, d)) = lane_pair(i, row.partner[k] as usize) else {
                    cross.push((i as u32, k as u32));
                    continue;
                };
                let s = offset.binary_search(&d).expect("every in-slab offset is a slot");
                let at = t * slot_count + s;
                let j = row.partner[k] as usize;
                // The lane's particle is the pair's one in tile t.
                bond_at[at][l] = if tile_i as usize == t {
                    k as u32
                } else {
                    pairs.of(j).find(i).expect("the pair lists are symmetric") as u32
                };
                slots[at].dw_over_r[l] = row.dw_over_r[k];
                slots[at].r0[l] = row.r0[k];
                slots[at].hourglass_weight[l] = row.hourglass_weight[k];
            }
        }
        let mut cross_start = vec![0u32];
        let mut cross_row = Vec::new();
        for i in 0..n {
            let row = pairs.of(i);
            cross_row
                .extend((0..row.len() as u32).filter(|&k| lane_pair(i, row.partner[k as usize] as usize).is_none()));
            cross_start.push(u32::try_from(cross_row.len()).map_err(|_| "too many cross pairs for 32-bit indices")?);
        }
        let mut state = vec![TileState::default(); run];
        for (tile, at) in state.iter_mut().zip(&particle_at) {
            for (l, &i) in at.iter().enumerate().filter(|(_, i)| **i != NO_PAIR) {
                let i = i as usize;
                set3(&mut tile.reference, l, x[i]);
                tile.volume[l] = volume[i];
                tile.mass[l] = mass[i];
            }
        }
        let motion = gradient::motion_states(&state);
        let tile_volume = state.iter().map(|s| s.volume).collect();
        let span = *offset.last().expect("at least one slot");
        let block = span.div_ceil(4).max(256);
        Ok(PairTiles {
            run,
            particle_at,
            tile_of,
            offset,
            bond: vec![[0.0; LANES]; slots.len()],
            slots,
            bond_at,
            cross_force: vec![PairForce::default(); cross.len()],
            cross,
            state,
            sums: vec![[[0.0; LANES]; 9]; run],
            gradient: vec![GradientSums::default(); LANES * run],
            weight: vec![[0.0; LANES]; 2 * slot_count * run],
            weights_stale: vec![true; run],
            motion,
            volume: tile_volume,
            cross_start,
            cross_row,
            block,
            reach: span.div_ceil(block),
        })
    }

    /// The share of the upper pairs that the lanes take.
    pub fn coverage(&self, pairs: &ReferencePairs) -> f64 {
        let upper: usize = (0..self.tile_of.len()).map(|i| pairs.of(i).len() - pairs.upper_start(i)).sum();
        1.0 - self.cross.len() as f64 / upper.max(1) as f64
    }

    /// Overwrites `out` with the pair forces on every particle, as `forces::pair_forces` does.
    /// `stale_rows` flags the particles whose bond rows changed since the last call of either pass
    /// (all at the first); their tiles' bond weights are gathered again, and the flags cleared.
    /// Tied to `forces::pair_forces` by the test `tiles::tests::the_lanes_give_the_pair_forces_of_the_scatter`.
    pub fn pair_forces(
        &mut self,
        pairs: &ReferencePairs,
        bonds: &[Vec<f64>],
        stale_rows: &mut [bool],
        input: &ForceInputs,
        out: &mut [ParticleForce],
    ) {
        self.gather_bonds(bonds, stale_rows);
        self.gather(input);
        let c = input.constants;
        match (c.viscosity_q1 > 0.0 || c.viscosity_q2 > 0.0, c.hourglass_alpha > 0.0) {
            // SAFETY: the flag is what `avx2_available()` found on this CPU.
            (true, true) => unsafe { self.forces::<true, true>(pairs, bonds, input, out, avx2_available()) },
            (true, false) => unsafe { self.forces::<true, false>(pairs, bonds, input, out, avx2_available()) },
            (false, true) => unsafe { self.forces::<false, true>(pairs, bonds, input, out, avx2_available()) },
            (false, false) => unsafe { self.forces::<false, false>(pairs, bonds, input, out, avx2_available()) },
        }
    }

    /// # Safety
    /// `avx2` may be true only where `avx2_available()` is.
    unsafe fn forces<const VISCOSITY: bool, const HOURGLASS: bool>(
        &mut self,
        pairs: &ReferencePairs,
        bonds: &[Vec<f64>],
        input: &ForceInputs,
        out: &mut [ParticleForce],
        avx2: bool,
    ) {
        let (run, slot_count) = (self.run, self.offset.len());
        let (offset, slots, bond, state) = (&self.offset, &self.slots, &self.bond, &self.state);
        let constants = &LaneConstants::of(&input.constants);
        self.sums.fill([[0.0; LANES]; 9]);
        for_each_window(&mut self.sums, self.block, self.reach, |start, window| {
            let tiles = start..(start + self.block).min(run);
            let job = TileJob { offset, slots, bond, state, slot_count, constants, start };
            #[cfg(target_arch = "x86_64")]
            if avx2 {
                // SAFETY: `avx2` is true only where `avx2_available()` found AVX2 (the caller's contract).
                return unsafe { job.run_avx2::<VISCOSITY, HOURGLASS>(tiles, window) };
            }
            let _ = avx2;
            job.run::<VISCOSITY, HOURGLASS>(tiles, window);
        });
        let sums = &self.sums;
        let tile_of = &self.tile_of;
        out.par_iter_mut().enumerate().for_each(|(i, f)| {
            let (t, l) = (tile_of[i].0 as usize, tile_of[i].1 as usize);
            let s = &sums[t];
            *f = ParticleForce {
                total: [s[0][l], s[1][l], s[2][l]],
                viscous: [s[3][l], s[4][l], s[5][l]],
                hourglass: [s[6][l], s[7][l], s[8][l]],
                ..ParticleForce::default()
            };
        });
        // The cross pairs: their forces in parallel, then summed one by one in row order.
        let cross = &self.cross;
        self.cross_force.par_iter_mut().zip(cross).for_each(|(f, &(i, k))| {
            let (i, k) = (i as usize, k as usize);
            let bond = bonds[i][k];
            if bond != 0.0 {
                let row = pairs.of(i);
                let j = row.partner[k] as usize;
                let s = Separation::of(input.position[i], input.position[j], input.constants.support);
                *f = pair_force::<VISCOSITY, HOURGLASS>(&row, k, j, bond, &s, input);
            }
        });
        for (f, &(i, k)) in self.cross_force.iter().zip(cross) {
            let (i, k) = (i as usize, k as usize);
            if bonds[i][k] != 0.0 {
                out[i].add(1.0, f);
                out[pairs.of(i).partner[k] as usize].add(-1.0, f);
            }
        }
    }

    /// The bond weights of every tile that holds a stale row, all its lanes, into the tiles, and
    /// those tiles marked for pass 1's weights; the flags cleared.
    fn gather_bonds(&mut self, bonds: &[Vec<f64>], stale_rows: &mut [bool]) {
        let slot_count = self.offset.len();
        let (particle_at, bond_at) = (&self.particle_at, &self.bond_at);
        (self.bond.par_chunks_mut(slot_count), &mut self.weights_stale).into_par_iter().enumerate().for_each(
            |(t, (weights, weights_stale))| {
                if !particle_at[t].iter().any(|&i| i != NO_PAIR && stale_rows[i as usize]) {
                    return;
                }
                *weights_stale = true;
                let bond_at = &bond_at[t * slot_count..(t + 1) * slot_count];
                for (l, &i) in particle_at[t].iter().enumerate() {
                    let row = (i != NO_PAIR).then(|| &bonds[i as usize]);
                    for (w, at) in weights.iter_mut().zip(bond_at) {
                        w[l] = match row {
                            Some(row) if at[l] != NO_PAIR => row[at[l] as usize],
                            _ => 0.0,
                        };
                    }
                }
            },
        );
        stale_rows.fill(false);
    }

    /// This step's particle state into the tiles, for pass 2.
    fn gather(&mut self, input: &ForceInputs) {
        let particle_at = &self.particle_at;
        self.state.par_iter_mut().enumerate().for_each(|(t, tile)| {
            for (l, &i) in particle_at[t].iter().enumerate().filter(|(_, i)| **i != NO_PAIR) {
                let i = i as usize;
                set3(&mut tile.position, l, input.position[i]);
                set3(&mut tile.velocity, l, input.velocity[i]);
                set9(&mut tile.deformation_gradient, l, &input.deformation_gradient[i].0);
                set9(&mut tile.pk1_corrected, l, &input.pk1_corrected[i].0);
                tile.undamaged[l] = input.undamaged[i];
                tile.plastic_strain[l] = input.plastic_strain[i];
            }
        });
    }
}

fn set3(field: &mut [Lane; 3], l: usize, v: Vec3) {
    for (c, x) in field.iter_mut().zip(v) {
        c[l] = x;
    }
}

fn set9(field: &mut [Lane; 9], l: usize, m: &[[f64; 3]; 3]) {
    for (q, c) in field.iter_mut().enumerate() {
        c[l] = m[q / 3][q % 3];
    }
}

/// Whether every lane is +-0 (as `lane == [0.0; LANES]`, NaN included): one test of the bits or-ed
/// together, the sign shifted out. Compared lane by lane, the compiler loaded the four values as
/// scalars and then built the vector of them again from those.
#[inline(always)]
fn all_zero(lane: &Lane) -> bool {
    lane.iter().fold(0, |bits, x| bits | x.to_bits()) << 1 == 0
}

/// One block of tiles' pairs: what a task reads.
struct TileJob<'a> {
    offset: &'a [usize],
    slots: &'a [SlotPairs],
    bond: &'a [Lane],
    state: &'a [TileState],
    slot_count: usize,
    constants: &'a LaneConstants,
    /// The first tile of the window the block writes.
    start: usize,
}

impl TileJob<'_> {
    /// The same code built for AVX2: four lanes a register instead of two. The operations, and so
    /// the bits, are those of `run` (no fused multiply-add).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn run_avx2<const VISCOSITY: bool, const HOURGLASS: bool>(
        &self,
        tiles: std::ops::Range<usize>,
        window: &mut [TileSums],
    ) {
        self.run::<VISCOSITY, HOURGLASS>(tiles, window)
    }

    #[inline(always)]
    fn run<const VISCOSITY: bool, const HOURGLASS: bool>(
        &self,
        tiles: std::ops::Range<usize>,
        window: &mut [TileSums],
    ) {
        let run = self.state.len();
        for t in tiles {
            let ti = &self.state[t];
            // Tile t's own pairs add to a local copy, as the scatter's rows do: nothing else writes
            // to t meanwhile (its partners here all sit in later tiles).
            let mut own = window[t - self.start];
            let slots = t * self.slot_count..(t + 1) * self.slot_count;
            for ((slot, bond), &d) in self.slots[slots.clone()].iter().zip(&self.bond[slots]).zip(self.offset) {
                if t + d >= run {
                    break; // offsets ascend: no lane has a pair in this slot or beyond
                }
                if all_zero(bond) {
                    continue;
                }
                let f = lane_forces::<VISCOSITY, HOURGLASS>(ti, &self.state[t + d], slot, bond, self.constants);
                let theirs = &mut window[t + d - self.start];
                // A lane without a pair adds +0.0 to its own sum and takes +0.0 from its partner's,
                // which leaves both as they were: a sum that starts at +0.0 is never -0.0. Taking f
                // away is adding -f, as the scatter does. The +0.0 is f's bits and-ed with a zero
                // mask: one `and` instruction a component, where a select compiled to three blends.
                let live = bond.map(|b| if b != 0.0 { u64::MAX } else { 0 });
                for q in 0..9 {
                    for l in 0..LANES {
                        let f = f64::from_bits(f[q][l].to_bits() & live[l]);
                        own[q][l] += f;
                        theirs[q][l] -= f;
                    }
                }
            }
            window[t - self.start] = own;
        }
    }
}

/// The constant subexpressions of `forces::Separation::of` and `forces::pair_force`, formed once a
/// pass as those form them, so with the same bits. Formed in the kernel, they were computed again
/// for every slot of every tile.
struct LaneConstants {
    /// The support radius H.
    support: f64,
    /// 0.1 H, the softening of 1 / r in the viscosity's approach rate.
    soft: f64,
    /// 0.01 H, the softening of 1 / r in the pair's direction.
    direction: f64,
    /// q1 c0, the viscosity's linear coefficient.
    linear_viscosity: f64,
    /// q2, the viscosity's quadratic coefficient.
    viscosity_q2: f64,
    /// The reference density rho0.
    density: f64,
    /// -alpha E, the hourglass stiffness.
    hourglass_stiffness: f64,
    /// alpha c0, the plastic hourglass form's viscosity.
    hourglass_viscosity: f64,
    /// The limit of a pair's rate of approach, VISCOUS_RATE_LIMIT c0.
    rate_limit: f64,
}

impl LaneConstants {
    fn of(c: &ForceConstants) -> LaneConstants {
        LaneConstants {
            support: c.support,
            soft: 0.1 * c.support,
            direction: 0.01 * c.support,
            linear_viscosity: c.viscosity_q1 * c.wave_speed,
            viscosity_q2: c.viscosity_q2,
            density: c.density,
            hourglass_stiffness: -c.hourglass_alpha * c.youngs_modulus,
            hourglass_viscosity: c.hourglass_alpha * c.wave_speed,
            rate_limit: VISCOUS_RATE_LIMIT * c.wave_speed,
        }
    }
}

/// The pair forces on the lanes of tile i from their partners in tile j, in lane l the operations of
/// `forces::pair_force` for that pair, in its order. A lane without a pair (bond weight 0) computes
/// something that is never summed. A change to `pair_force` (where the physics and its comments
/// live) or to `Separation::of` must go here and into `LaneConstants` too.
/// Tied to `forces::pair_force` by the test `tiles::tests::the_lanes_give_the_pair_forces_of_the_scatter`.
#[inline(always)]
fn lane_forces<const VISCOSITY: bool, const HOURGLASS: bool>(
    ti: &TileState,
    tj: &TileState,
    slot: &SlotPairs,
    bond: &Lane,
    c: &LaneConstants,
) -> TileSums {
    let h = c.support;
    let mut out = [[0.0; LANES]; 9];
    for l in 0..LANES {
        let dx = [0, 1, 2].map(|a| tj.position[a][l] - ti.position[a][l]);
        let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
        let (inv_soft, inv_direction) = (1.0 / (r + c.soft), 1.0 / (r + c.direction));
        let dx0 = [0, 1, 2].map(|a| tj.reference[a][l] - ti.reference[a][l]);
        let (bond, dw_over_r) = (bond[l], slot.dw_over_r[l]);
        let vol_ij = ti.volume[l] * tj.volume[l] * bond;

        let (pi, pj) = (&ti.pk1_corrected, &tj.pk1_corrected);
        let g = [dw_over_r * dx0[0], dw_over_r * dx0[1], dw_over_r * dx0[2]];
        let mut total = [0.0; 3];
        for (k, t) in total.iter_mut().enumerate() {
            let (a, b) = (3 * k, 3 * k);
            *t = -vol_ij
                * ((pi[a][l] + pj[b][l]) * g[0]
                    + (pi[a + 1][l] + pj[b + 1][l]) * g[1]
                    + (pi[a + 2][l] + pj[b + 2][l]) * g[2]);
        }

        let dv = [0, 1, 2].map(|a| tj.velocity[a][l] - ti.velocity[a][l]);
        // f64::clamp's values, without its panic on NaN bounds, as below.
        let (lo, hi, w) = (-c.rate_limit, c.rate_limit, (dx[0] * dv[0] + dx[1] * dv[1] + dx[2] * dv[2]) * inv_soft);
        let w = if w < lo {
            lo
        } else if w > hi {
            hi
        } else {
            w
        };
        let mu = h * w * inv_soft;
        let slope = dw_over_r * slot.r0[l];

        let mut viscous = [0.0; 3];
        if VISCOSITY {
            let approach = if mu < 0.0 { mu } else { 0.0 };
            let pressure = -(c.linear_viscosity + c.viscosity_q2 * approach.abs()) * approach / c.density;
            let magnitude = bond * (ti.mass[l] * tj.mass[l]) * pressure * slope * inv_direction;
            viscous = [magnitude * dx[0], magnitude * dx[1], magnitude * dx[2]];
        }

        let mut hourglass = [0.0; 3];
        if HOURGLASS {
            let (fi, fj) = (&ti.deformation_gradient, &tj.deformation_gradient);
            let (mut projected, mut error_squared) = (0.0, 0.0);
            for (k, &d) in dx.iter().enumerate() {
                let a = 3 * k;
                let predicted = (fi[a][l] + fj[a][l]) * 0.5 * dx0[0]
                    + (fi[a + 1][l] + fj[a + 1][l]) * 0.5 * dx0[1]
                    + (fi[a + 2][l] + fj[a + 2][l]) * 0.5 * dx0[2];
                let gamma = predicted - d;
                projected += gamma * d;
                error_squared += gamma * gamma;
            }
            let intact = ti.undamaged[l] * tj.undamaged[l];
            let plastic = ti.plastic_strain[l].max(tj.plastic_strain[l]) > PLASTIC_HOURGLASS_STRAIN;
            // Both forms in every lane, then one chosen: selects, where branches kept the compiler
            // from running the lanes as one vector.
            let error = (error_squared.sqrt() / slot.r0[l]).max(HOURGLASS_ERROR_FLOOR);
            let pressure = -(error * c.hourglass_viscosity) * mu / c.density;
            let viscous_form = intact * (bond * (ti.mass[l] * tj.mass[l]) * pressure * slope * inv_direction);
            // f64::clamp's values, without its panic on NaN bounds (a lane without a pair may hold them).
            let (lo, hi, x) = (-0.1 * r, 0.1 * r, projected * inv_soft);
            let clamped = if x < lo {
                lo
            } else if x > hi {
                hi
            } else {
                x
            };
            let spring_form =
                intact * (c.hourglass_stiffness * vol_ij * slot.hourglass_weight[l] * 0.5 * clamped * inv_direction);
            let growing = mu * projected < 0.0;
            let magnitude = if !plastic {
                spring_form
            } else if growing {
                viscous_form
            } else {
                0.0
            };
            hourglass = [magnitude * dx[0], magnitude * dx[1], magnitude * dx[2]];
        }
        for a in 0..3 {
            out[a][l] = total[a] + viscous[a] + hourglass[a];
            out[3 + a][l] = viscous[a];
            out[6 + a][l] = hourglass[a];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::forces::{ForceConstants, pair_forces};
    use crate::solver::kernel::{Kernel, KernelKind};
    use crate::solver::kinematics::gradient_sums;
    use crate::solver::neighbours::NeighbourList;
    use crate::solver::tensor::Mat3;

    /// A deterministic value in [-1, 1) from a key.
    fn noise(key: u64) -> f64 {
        let mut z = key.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// Pass 2's inputs on a 40 x 30 x 6 lattice at 1 mm: every field randomised, a tenth of the
    /// bonds broken and the rest weakened, the same weight in both rows of a pair.
    struct Case {
        pairs: ReferencePairs,
        bonds: Vec<Vec<f64>>,
        mass: Vec<f64>,
        volume: Vec<f64>,
        position: Vec<Vec3>,
        velocity: Vec<Vec3>,
        deformation_gradient: Vec<Mat3>,
        pk1: Vec<Mat3>,
        undamaged: Vec<f64>,
        plastic_strain: Vec<f64>,
        kernel: Kernel,
    }

    fn case(jitter: f64) -> Case {
        let dx = 1e-3;
        let mut reference = Vec::new();
        for z in 0..6 {
            for y in 0..30 {
                for x in 0..40 {
                    let key = reference.len() as u64 * 3;
                    let site = [x as f64, y as f64, z as f64];
                    reference.push([0, 1, 2].map(|a| dx * (site[a] + jitter * noise(key + a as u64))));
                }
            }
        }
        let n = reference.len();
        let kernel = Kernel::new(KernelKind::CubicSpline, 1.2 * dx);
        let pairs = ReferencePairs::build(&reference, &NeighbourList::build(&reference, kernel.support()), &kernel);
        let bonds = (0..n)
            .map(|i| {
                let row = pairs.of(i);
                row.partner
                    .iter()
                    .map(|&j| {
                        let key = (i.min(j as usize) * n + i.max(j as usize)) as u64;
                        let w = 0.5 * (noise(key) + 1.0);
                        if w < 0.1 { 0.0 } else { w }
                    })
                    .collect()
            })
            .collect();
        let field = |i: usize, k: u64, scale: f64| scale * noise(1_000_003 * i as u64 + k);
        let matrix = |i: usize, k: u64, diagonal: f64, scale: f64| {
            Mat3(std::array::from_fn(|r| {
                std::array::from_fn(
                    |c| if r == c { diagonal } else { 0.0 } + field(i, k + 3 * r as u64 + c as u64, scale),
                )
            }))
        };
        let volume: Vec<f64> = (0..n).map(|i| dx * dx * dx * (1.0 + field(i, 1, 0.3))).collect();
        Case {
            mass: volume.iter().map(|v| 2207.0 * v).collect(),
            position: (0..n).map(|i| [0, 1, 2].map(|a| reference[i][a] + field(i, 2 + a as u64, 0.05 * dx))).collect(),
            velocity: (0..n).map(|i| [0, 1, 2].map(|a| field(i, 5 + a as u64, 50.0))).collect(),
            deformation_gradient: (0..n).map(|i| matrix(i, 10, 1.0, 0.02)).collect(),
            pk1: (0..n).map(|i| matrix(i, 20, 0.0, 3e7)).collect(),
            // Cracks of every opening, and plastic strains on both sides of the hourglass switch.
            undamaged: (0..n).map(|i| (field(i, 30, 1.0) + 1.0).min(1.0)).collect(),
            plastic_strain: (0..n).map(|i| (field(i, 31, 2e-3)).max(0.0)).collect(),
            volume,
            bonds,
            pairs,
            kernel,
        }
    }

    impl Case {
        fn input(&self) -> ForceInputs<'_> {
            ForceInputs {
                constants: ForceConstants {
                    support: self.kernel.support(),
                    wave_speed: 3770.0,
                    density: 2207.0,
                    youngs_modulus: 29.7e9,
                    viscosity_q1: 1.0,
                    viscosity_q2: 2.0,
                    hourglass_alpha: 1.0,
                },
                mass: &self.mass,
                volume: &self.volume,
                position: &self.position,
                velocity: &self.velocity,
                deformation_gradient: &self.deformation_gradient,
                pk1_corrected: &self.pk1,
                undamaged: &self.undamaged,
                plastic_strain: &self.plastic_strain,
            }
        }

        fn tiles(&self) -> Option<PairTiles> {
            PairTiles::build(&self.pairs, 1e-3, &self.mass, &self.volume).ok()
        }
    }

    fn components(f: &ParticleForce) -> [f64; 9] {
        std::array::from_fn(|q| [f.total, f.viscous, f.hourglass][q / 3][q % 3])
    }

    /// The same pair forces summed in another order: every component agrees with the scatter's to a
    /// few roundings of the largest pair force, about 60 of which a particle sums.
    #[test]
    fn the_lanes_give_the_pair_forces_of_the_scatter() {
        let case = case(0.0);
        let input = case.input();
        let mut tiles = case.tiles().expect("a lattice takes the lanes");
        assert!(tiles.coverage(&case.pairs) > 0.8, "coverage {}", tiles.coverage(&case.pairs));
        let n = case.mass.len();
        let (mut lanes, mut rows) = (vec![ParticleForce::default(); n], vec![ParticleForce::default(); n]);
        tiles.pair_forces(&case.pairs, &case.bonds, &mut vec![true; n], &input, &mut lanes);
        pair_forces(&case.pairs, &case.bonds, &input, &mut rows);
        for q in 0..9 {
            let scale = rows.iter().map(|f| components(f)[q].abs()).fold(0.0, f64::max);
            assert!(scale > 0.0);
            for i in 0..n {
                let (a, b) = (components(&lanes[i])[q], components(&rows[i])[q]);
                // 60 terms, each rounded once more or less: 60 * 1.1e-16 of the largest, with a margin.
                assert!((a - b).abs() <= 1e-13 * scale, "particle {i}, component {q}: {a:e} against {b:e}");
            }
        }
    }

    /// The AVX2 build of the lanes and the plain one give the same bits, pass 2's forces and pass 1's
    /// sums.
    #[test]
    fn the_vector_width_does_not_change_a_bit() {
        if !avx2_available() {
            // CI runs on AVX2 machines (the project's kind), and there the comparison must run: it
            // fails rather than passes having compared nothing, as the pvbatch and Slurm tests do.
            assert!(std::env::var("CI").is_err(), "no AVX2 on this CI machine: the AVX2 build is not compared");
            eprintln!("no AVX2 here: nothing to compare (CI requires it)");
            return;
        }
        let case = case(0.0);
        let input = case.input();
        let mut tiles = case.tiles().expect("a lattice takes the lanes");
        let n = case.mass.len();
        tiles.gather_bonds(&case.bonds, &mut vec![true; n]);
        tiles.gather(&input);
        tiles.gather_motion(&case.position, &case.velocity);
        tiles.refresh_weights();
        let run = |tiles: &mut PairTiles, avx2: bool| {
            let mut forces = vec![ParticleForce::default(); n];
            // SAFETY: AVX2 was found above.
            unsafe {
                tiles.forces::<true, true>(&case.pairs, &case.bonds, &input, &mut forces, avx2);
                tiles.tile_gradients(avx2);
            }
            let forces = forces.iter().flat_map(|f| components(f).map(f64::to_bits));
            let sums = tiles.gradient.iter().flat_map(|g| gradient_components(g).map(f64::to_bits));
            forces.chain(sums).collect::<Vec<_>>()
        };
        let plain = run(&mut tiles, false);
        assert!(run(&mut tiles, true) == plain);
    }

    /// Particle i's pair sums over its row as pass 1's row path sums them (`kinematics::gradient_sums`),
    /// and the sum of the terms' magnitudes.
    fn row_gradient_sums(case: &Case, i: usize) -> (GradientSums, [f64; 18]) {
        let row = case.pairs.of(i);
        let mut magnitude = [0.0; 18];
        for (k, &bond) in case.bonds[i].iter().enumerate() {
            let mut term = GradientSums::default();
            term.add_pair(row, k, bond, &case.volume, &case.position, &case.velocity);
            for (m, t) in magnitude.iter_mut().zip(gradient_components(&term)) {
                *m += t.abs();
            }
        }
        (gradient_sums(row, &case.bonds[i], &case.volume, &case.position, &case.velocity), magnitude)
    }

    fn gradient_components(g: &GradientSums) -> [f64; 18] {
        std::array::from_fn(|q| [g.du_g, g.dv_g][q / 9][q % 9 / 3][q % 3])
    }

    /// Asserts that the lanes' sums of particle i are its row's terms summed in another order.
    /// Reordering a sum of n terms moves it by at most gamma_{n-1} sum |t| (Higham, Accuracy and
    /// Stability, §4.2), each of the two orders by that much, and the terms themselves are the same
    /// bits.
    fn assert_reordered(case: &Case, i: usize, lanes: &GradientSums, context: &str) {
        let (rows, magnitude) = row_gradient_sums(case, i);
        let n = case.pairs.of(i).len() as f64;
        let u = f64::EPSILON / 2.0;
        let gamma = (n - 1.0) * u / (1.0 - (n - 1.0) * u);
        for (q, (a, b)) in gradient_components(lanes).into_iter().zip(gradient_components(&rows)).enumerate() {
            assert!(
                (a - b).abs() <= 2.0 * gamma * magnitude[q],
                "{context}, particle {i}, component {q}: {a:e} against {b:e}"
            );
        }
    }

    /// The lanes' pass-1 sums are the rows' terms summed in another order (`assert_reordered`), on a
    /// regular and on a jittered lattice (where more pairs cross the lanes).
    #[test]
    fn the_lanes_give_the_gradient_sums_of_the_rows() {
        for jitter in [0.0, 0.1] {
            let case = case(jitter);
            let mut tiles = case.tiles().expect("a lattice takes the lanes");
            let n = case.mass.len();
            tiles.sum_gradients(&case.bonds, &mut vec![true; n], &case.position, &case.velocity);
            for i in 0..n {
                let lanes = tiles.gradient_sums_of(
                    &case.pairs,
                    i,
                    &case.bonds[i],
                    &case.volume,
                    &case.position,
                    &case.velocity,
                );
                assert_reordered(&case, i, &lanes, &format!("jitter {jitter}"));
            }
        }
    }

    /// The bond weights the sums use follow the rows: after a bond breaks and its rows are flagged,
    /// the lanes give the rows' sums again, and without the flag they keep the old weights.
    #[test]
    fn the_sums_follow_the_bonds_of_the_stale_rows() {
        let mut case = case(0.0);
        let mut tiles = case.tiles().expect("a lattice takes the lanes");
        let n = case.mass.len();
        tiles.sum_gradients(&case.bonds, &mut vec![true; n], &case.position, &case.velocity);
        let i = n / 2;
        let k = case.bonds[i].iter().position(|&b| b > 0.0).expect("an intact bond");
        let j = case.pairs.of(i).partner[k] as usize;
        let kj = case.pairs.of(j).find(i).expect("the pair lists are symmetric");
        case.bonds[i][k] = 0.0;
        case.bonds[j][kj] = 0.0;
        let of = |tiles: &PairTiles, p: usize| {
            tiles.gradient_sums_of(&case.pairs, p, &case.bonds[p], &case.volume, &case.position, &case.velocity)
        };
        let mut stale = vec![false; n];
        tiles.sum_gradients(&case.bonds, &mut stale, &case.position, &case.velocity);
        let unflagged = [of(&tiles, i), of(&tiles, j)];
        (stale[i], stale[j]) = (true, true);
        tiles.sum_gradients(&case.bonds, &mut stale, &case.position, &case.velocity);
        assert!(!stale[i] && !stale[j], "the flags are cleared");
        for (p, old) in [i, j].into_iter().zip(unflagged) {
            let new = of(&tiles, p);
            assert_reordered(&case, p, &new, "after the flags");
            // The pair is in the lanes (i and j share a lane on this regular lattice), so the stale
            // weights it kept were visible.
            assert_ne!(gradient_components(&old), gradient_components(&new), "particle {p}");
        }
    }

    /// A jittered packing still finds its sites; one whose particles share sites, or too few particles
    /// for a run of tiles, take the scatter.
    #[test]
    fn only_a_lattice_takes_the_lanes() {
        assert!(case(0.1).tiles().is_some());
        assert!(case(0.45).tiles().is_none());
        let small: Vec<Vec3> = (0..1000).map(|i| [(i % 10) as f64, (i / 10 % 10) as f64, (i / 100) as f64]).collect();
        let kernel = Kernel::new(KernelKind::CubicSpline, 1.2);
        let pairs = ReferencePairs::build(&small, &NeighbourList::build(&small, kernel.support()), &kernel);
        assert!(PairTiles::build(&pairs, 1.0, &vec![1.0; 1000], &vec![1.0; 1000]).is_err());
    }
}
