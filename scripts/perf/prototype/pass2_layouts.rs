// Stand-alone prototype behind the tiles of docs/PERFORMANCE.md (its 2026-12-17 entry, in git):
// pass 2's three pair terms (stress, viscosity, hourglass) on the paper target's 90 x 90 x 10 lattice
// with random state, one thread, in three layouts; it prints ms per pass, ns per pair and the
// largest difference from layout A. Not part of the crate; run by
// scripts/perf/prototype-pass2-layouts.sh. Environment: XMID=1
// numbers C's tiles with the slab width as the middle axis (span 470 instead of 1,810), AMID=1
// renumbers A's particles in slabs (B is then skipped), REPS sets the passes timed (10).
// (C) AoSoA across slabs: tile t holds particle t of each of 4 slabs; the layout solver::tiles took.
// Prototype: pass 2 (stress + viscosity + hourglass pair forces) of the paper target's lattice,
// (A) as the solver does it: CSR rows, AoS state, upper-half scatter, scalar;
// (B) slot-major: lanes of 4 consecutive particles i, one lattice offset at a time, SoA state,
//     contiguous loads at j = i + d, bond weight 0 where (i, i + d) is not a pair.
use std::time::Instant;

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];
const W: usize = 4;
type L = [f64; W];

#[derive(Clone, Copy, Default)]
struct Tile { x: [L; 3], v: [L; 3], xr: [L; 3], f: [L; 9], p: [L; 9], vol: L, mass: L }

struct Consts { h: f64, c0: f64, rho: f64, e: f64, q1: f64, q2: f64, alpha: f64 }

struct Rng(u64);
impl Rng { fn next(&mut self) -> f64 { self.0 ^= self.0 << 13; self.0 ^= self.0 >> 7; self.0 ^= self.0 << 17; (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5 } }

fn kernel_dw_over_r(r: f64, h: f64) -> (f64, f64) {
    // cubic spline on support H = h (q = 2r/H), 3D; only shape matters for timing
    let q = 2.0 * r / h; let s = 8.0 / (std::f64::consts::PI * h * h * h);
    let (w, dw) = if q < 1.0 { (s * (1.0 - 1.5 * q * q + 0.75 * q * q * q), s * (-3.0 * q + 2.25 * q * q) * 2.0 / h) }
        else if q < 2.0 { (s * 0.25 * (2.0 - q).powi(3), -s * 0.75 * (2.0 - q).powi(2) * 2.0 / h) } else { (0.0, 0.0) };
    (w, dw / r)
}

fn main() {
    let (nx, ny, nz) = (90usize, 90usize, 10usize);
    let dx = 0.005; let h = 2.4 * dx; let n = nx * ny * nz;
    let nxq0 = 18;
    let amid = std::env::var("AMID").is_ok();
    let idx = |x: usize, y: usize, z: usize| if amid { z + nz * ((x % nxq0) + nxq0 * (y + ny * (x / nxq0))) } else { z + nz * (y + ny * x) };
    let c = Consts { h, c0: 3800.0, rho: 2207.0, e: 30e9, q1: 1.0, q2: 0.0, alpha: 1.0 };
    // offsets within the support, upper half by linear index
    let mut offs = vec![];
    for ox in -2i64..=2 { for oy in -2i64..=2 { for oz in -2i64..=2 {
        let r2 = (ox * ox + oy * oy + oz * oz) as f64;
        let d = oz + nz as i64 * (oy + ny as i64 * ox);
        if r2 > 0.0 && (r2.sqrt() * dx) < h && d > 0 { offs.push((ox, oy, oz, d as usize)); }
    }}}
    offs.sort_by_key(|o| o.3);
    let span = offs.last().unwrap().3;
    println!("particles {n}, upper offsets {}, span {span}", offs.len());
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let np = n + span + W; // padded for j = i + d
    let mut reference = vec![[0.0; 3]; np]; let mut pos = vec![[0.0; 3]; np]; let mut vel = vec![[0.0; 3]; np];
    let mut fgrad = vec![[[0.0; 3]; 3]; np]; let mut pk1 = vec![[[0.0; 3]; 3]; np];
    let mut vol = vec![0.0; np]; let mut mass = vec![0.0; np];
    for x in 0..nx { for y in 0..ny { for z in 0..nz {
        let i = idx(x, y, z);
        reference[i] = [x as f64 * dx, y as f64 * dx, z as f64 * dx];
        for a in 0..3 { pos[i][a] = reference[i][a] + 1e-5 * rng.next(); vel[i][a] = 10.0 * rng.next(); }
        for a in 0..3 { for b in 0..3 { fgrad[i][a][b] = if a == b { 1.0 } else { 0.0 } + 1e-3 * rng.next(); pk1[i][a][b] = 1e7 * rng.next(); } }
        vol[i] = dx * dx * dx * (1.0 + 0.1 * rng.next()); mass[i] = 2207.0 * vol[i];
    }}}
    // (A) CSR upper rows, in index order, partners ascending
    let mut coord = vec![(0usize, 0usize, 0usize); n];
    for x in 0..nx { for y in 0..ny { for z in 0..nz { coord[idx(x, y, z)] = (x, y, z); }}}
    let mut row_start = vec![0usize]; let mut partner = vec![]; let mut dwr = vec![]; let mut r0v = vec![]; let mut hw = vec![];
    let mut aspan = 0;
    for i in 0..n {
        let (x, y, z) = coord[i];
        let mut row = vec![];
        for ox in -2i64..=2 { for oy in -2i64..=2 { for oz in -2i64..=2 {
            let r2 = (ox * ox + oy * oy + oz * oz) as f64;
            if !(r2 > 0.0 && (r2.sqrt() * dx) < h) { continue; }
            let (px, py, pz) = (x as i64 + ox, y as i64 + oy, z as i64 + oz);
            if px < 0 || py < 0 || pz < 0 || px >= nx as i64 || py >= ny as i64 || pz >= nz as i64 { continue; }
            let j = idx(px as usize, py as usize, pz as usize);
            if j > i { row.push((j, r2.sqrt() * dx)); }
        }}}
        row.sort_by_key(|p| p.0);
        for (j, r0) in row { let (w, d) = kernel_dw_over_r(r0, h); aspan = aspan.max(j - i); partner.push(j as u32); dwr.push(d); r0v.push(r0); hw.push(w / (r0 * r0 + 0.01 * h * h)); }
        row_start.push(partner.len());
    }
    println!("A span {aspan}");
    let bonds = vec![1.0; partner.len()];
    println!("upper pairs {}", partner.len());
    // (B) slot-major bond weights and per-slot reference data
    let ns = offs.len();
    let mut sbond = vec![0.0; ns * np];
    let mut slot_dwr = vec![0.0; ns]; let mut slot_r0 = vec![0.0; ns]; let mut slot_hw = vec![0.0; ns];
    for (s, &(ox, oy, oz, _)) in offs.iter().enumerate() {
        let r0 = ((ox * ox + oy * oy + oz * oz) as f64).sqrt() * dx; let (w, d) = kernel_dw_over_r(r0, h);
        slot_dwr[s] = d; slot_r0[s] = r0; slot_hw[s] = w / (r0 * r0 + 0.01 * h * h);
        for x in 0..nx { for y in 0..ny { for z in 0..nz {
            let (px, py, pz) = (x as i64 + ox, y as i64 + oy, z as i64 + oz);
            if px < 0 || py < 0 || pz < 0 || px >= nx as i64 || py >= ny as i64 || pz >= nz as i64 { continue; }
            sbond[s * np + idx(x, y, z)] = 1.0;
        }}}
    }
    let soa3 = |f: &Vec<V3>| -> [Vec<f64>; 3] { std::array::from_fn(|a| f.iter().map(|v| v[a]).collect()) };
    let soa9 = |f: &Vec<M3>| -> [Vec<f64>; 9] { std::array::from_fn(|k| f.iter().map(|m| m[k / 3][k % 3]).collect()) };
    let (sx, sv, sref, sf, sp) = (soa3(&pos), soa3(&vel), soa3(&reference), soa9(&fgrad), soa9(&pk1));

    let reps = std::env::var("REPS").map(|r| r.parse().unwrap()).unwrap_or(10);
    let mut out_a = vec![[[0.0; 3]; 3]; np];
    let t = Instant::now();
    for _ in 0..reps {
        for o in out_a.iter_mut() { *o = [[0.0; 3]; 3]; }
        run_a(&c, n, &row_start, &bonds, &partner, &dwr, &r0v, &hw, &pos, &vel, &reference, &fgrad, &pk1, &vol, &mass, &mut out_a);
    }
    let ta = t.elapsed().as_secs_f64() / reps as f64;
    let mut out_b: [Vec<f64>; 9] = std::array::from_fn(|_| vec![0.0; np]);
    let t = Instant::now();
    for _ in 0..if amid { 0 } else { reps } {
        for o in out_b.iter_mut() { o.fill(0.0); }
        for i0 in (0..n).step_by(W) {
            let mut own = [[0.0f64; W]; 9];
            for s in 0..ns {
                let d = offs[s].3;
                let bond: L = sbond[s * np + i0..s * np + i0 + W].try_into().unwrap();
                if bond == [0.0; W] { continue; }
                let f = pair_b(&c, i0, i0 + d, slot_dwr[s], slot_r0[s], slot_hw[s], bond, &sx, &sv, &sref, &sf, &sp, &vol, &mass);
                for q in 0..9 {
                    let o: &mut L = (&mut out_b[q][i0 + d..i0 + d + W]).try_into().unwrap();
                    for l in 0..W { own[q][l] += f[q][l]; o[l] -= f[q][l]; }
                }
            }
            for q in 0..9 { let o: &mut L = (&mut out_b[q][i0..i0 + W]).try_into().unwrap(); for l in 0..W { o[l] += own[q][l]; } }
        }
    }
    let tb = t.elapsed().as_secs_f64() / reps as f64;
    // (C) AoSoA across quarters: tile t holds particles t + l Q, l = 0..4, the quarters cut along x.
    // Every lane sees the same stencil at the same tile offset d: aligned loads, no gathers.
    let nxq = nx.div_ceil(W);
    let q = nxq * ny * nz; // tiles (quarter particles)
    let xmid = std::env::var("XMID").is_ok_and(|v| !v.is_empty());
    let qidx = |xq: usize, y: usize, z: usize| if xmid { z + nz * (xq + nxq * y) } else { z + nz * (y + ny * xq) };
    let cd = |ox: i64, oy: i64, oz: i64| if xmid { oz + nz as i64 * (ox + nxq as i64 * oy) } else { oz + nz as i64 * (oy + ny as i64 * ox) };
    let mut coffs = vec![];
    for ox in -2i64..=2 { for oy in -2i64..=2 { for oz in -2i64..=2 {
        let r2 = (ox * ox + oy * oy + oz * oz) as f64;
        let d = cd(ox, oy, oz);
        if r2 > 0.0 && (r2.sqrt() * dx) < h && d > 0 { coffs.push((ox, oy, oz, d as usize)); }
    }}}
    coffs.sort_by_key(|o| o.3);
    let cspan = coffs.last().unwrap().3;
    println!("C span {cspan} tiles");
    let (mut cdwr, mut cr0, mut chw) = (vec![], vec![], vec![]);
    for &(ox, oy, oz, _) in &coffs { let r0 = ((ox * ox + oy * oy + oz * oz) as f64).sqrt() * dx; let (w, d) = kernel_dw_over_r(r0, h); cdwr.push(d); cr0.push(r0); chw.push(w / (r0 * r0 + 0.01 * h * h)); }
    let nt = q + cspan + 1;
    let mut tiles = vec![Tile::default(); nt];
    let mut global = vec![[usize::MAX; W]; nt];
    for xq in 0..nxq { for y in 0..ny { for z in 0..nz { for l in 0..W {
        let x = xq + l * nxq; if x >= nx { continue; }
        let (t, i) = (qidx(xq, y, z), idx(x, y, z));
        global[t][l] = i;
        let tl = &mut tiles[t];
        for a in 0..3 { tl.x[a][l] = pos[i][a]; tl.v[a][l] = vel[i][a]; tl.xr[a][l] = reference[i][a]; }
        for k in 0..9 { tl.f[k][l] = fgrad[i][k / 3][k % 3]; tl.p[k][l] = pk1[i][k / 3][k % 3]; }
        tl.vol[l] = vol[i]; tl.mass[l] = mass[i];
    }}}}
    // per slot, per tile: lane mask (pair inside the lane's quarter); cross-quarter pairs go to a list
    let mut cbond = vec![[0.0; W]; coffs.len() * nt];
    let mut cross = vec![]; // (i, j, slot)
    for (s, &(ox, oy, oz, d)) in coffs.iter().enumerate() {
        for xq in 0..nxq { for y in 0..ny { for z in 0..nz { for l in 0..W {
            let x = xq + l * nxq; if x >= nx { continue; }
            let (px, py, pz) = (x as i64 + ox, y as i64 + oy, z as i64 + oz);
            if px < 0 || py < 0 || pz < 0 || px >= nx as i64 || py >= ny as i64 || pz >= nz as i64 { continue; }
            let pxq = xq as i64 + ox;
            if pxq >= 0 && pxq < nxq as i64 && (pxq as usize + l * nxq) < nx { cbond[s * nt + qidx(xq, y, z)][l] = 1.0; let _ = d; }
            else { cross.push((idx(x, y, z), idx(px as usize, py as usize, pz as usize), s)); }
        }}}}
    }
    println!("C: tiles {q}, cross-quarter pairs {} ({:.1} %)", cross.len(), 100.0 * cross.len() as f64 / partner.len() as f64);
    let mut out_c = vec![[[0.0; W]; 9]; nt];
    let mut out_x = vec![[[0.0; 3]; 3]; np];
    let t = Instant::now();
    for _ in 0..reps {
        for o in out_c.iter_mut() { *o = [[0.0; W]; 9]; }
        for o in out_x.iter_mut() { *o = [[0.0; 3]; 3]; }
        run_c(&c, q, coffs.len(), nt, &tiles, &cbond, &coffs, &cdwr, &cr0, &chw, &mut out_c);
        for &(i, j, s) in &cross {
            let f = pair_a(&c, i, j, cdwr[s], cr0[s], chw[s], 1.0, &pos, &vel, &reference, &fgrad, &pk1, &vol, &mass);
            for a in 0..3 { for b in 0..3 { out_x[i][a][b] += f[a][b]; out_x[j][a][b] -= f[a][b]; } }
        }
    }
    let tc = t.elapsed().as_secs_f64() / reps as f64;
    let mut maxc = 0.0f64; let mut scl = 0.0f64;
    for i in 0..n { for k in 0..9 { scl = scl.max(out_a[i][k / 3][k % 3].abs()); } }
    for t0 in 0..q { for l in 0..W { let i = global[t0][l]; if i == usize::MAX { continue; }
        for k in 0..9 { maxc = maxc.max((out_a[i][k / 3][k % 3] - out_c[t0][k][l] - out_x[i][k / 3][k % 3]).abs() / scl); } } }
    println!("C (AoSoA across quarters, {W} lanes): {:.2} ms/pass, {:.1} ns/pair, {:.2}x; max difference / max force {maxc:.2e}", tc * 1e3, tc / partner.len() as f64 * 1e9, ta / tc);
    let mut maxrel = 0.0f64; let mut scale = 0.0f64;
    for i in 0..n { for q in 0..9 { scale = scale.max(out_a[i][q / 3][q % 3].abs()); } }
    for i in 0..n { for q in 0..9 { maxrel = maxrel.max((out_a[i][q / 3][q % 3] - out_b[q][i]).abs() / scale); } }
    let pairs = partner.len() as f64;
    println!("A (CSR, AoS, scalar): {:.2} ms/pass, {:.1} ns/pair", ta * 1e3, ta / pairs * 1e9);
    println!("B (slot-major, SoA, {W} lanes): {:.2} ms/pass, {:.1} ns/pair, {:.2}x; max difference / max force {maxrel:.2e}", tb * 1e3, tb / pairs * 1e9, ta / tb);
}

#[inline(always)]
fn pair_a(c: &Consts, i: usize, j: usize, dw: f64, r0: f64, hw: f64, bond: f64, pos: &[V3], vel: &[V3], refp: &[V3], fg: &[M3], pk: &[M3], vol: &[f64], mass: &[f64]) -> [V3; 3] {
    let h = c.h;
    let dx = [pos[j][0] - pos[i][0], pos[j][1] - pos[i][1], pos[j][2] - pos[i][2]];
    let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
    let (inv_soft, inv_dir) = (1.0 / (r + 0.1 * h), 1.0 / (r + 0.01 * h));
    let dx0 = [refp[j][0] - refp[i][0], refp[j][1] - refp[i][1], refp[j][2] - refp[i][2]];
    let vol_ij = vol[i] * vol[j] * bond;
    let g = [dw * dx0[0], dw * dx0[1], dw * dx0[2]];
    let (pi, pj) = (&pk[i], &pk[j]);
    let mut total = [0.0; 3];
    for k in 0..3 { total[k] = -vol_ij * ((pi[k][0] + pj[k][0]) * g[0] + (pi[k][1] + pj[k][1]) * g[1] + (pi[k][2] + pj[k][2]) * g[2]); }
    let dv = [vel[j][0] - vel[i][0], vel[j][1] - vel[i][1], vel[j][2] - vel[i][2]];
    let mu = h * (dx[0] * dv[0] + dx[1] * dv[1] + dx[2] * dv[2]) * inv_soft * inv_soft;
    let pressure = -(c.q1 * c.c0 + c.q2 * mu.abs()) * mu / c.rho;
    let m = bond * (mass[i] * mass[j]) * pressure * dw * r0 * inv_dir;
    let visc = [m * dx[0], m * dx[1], m * dx[2]];
    let (fi, fj) = (&fg[i], &fg[j]);
    let mut proj = 0.0;
    for k in 0..3 {
        let pred = (fi[k][0] + fj[k][0]) * 0.5 * dx0[0] + (fi[k][1] + fj[k][1]) * 0.5 * dx0[1] + (fi[k][2] + fj[k][2]) * 0.5 * dx0[2];
        proj += (pred - dx[k]) * dx[k];
    }
    let proj = (proj * inv_soft).clamp(-0.1 * r, 0.1 * r);
    let m = -c.alpha * c.e * vol_ij * hw * 0.5 * proj * inv_dir;
    let hg = [m * dx[0], m * dx[1], m * dx[2]];
    for a in 0..3 { total[a] = total[a] + visc[a] + hg[a]; }
    [total, visc, hg]
}

#[inline(always)]
fn pair_b(c: &Consts, i0: usize, j0: usize, dw: f64, r0: f64, hw: f64, bond: L, x: &[Vec<f64>; 3], v: &[Vec<f64>; 3], xr: &[Vec<f64>; 3], fg: &[Vec<f64>; 9], pk: &[Vec<f64>; 9], vol: &[f64], mass: &[f64]) -> [L; 9] {
    let h = c.h;
    let mut out = [[0.0; W]; 9];
    let sl = |a: &[f64], at: usize| -> [f64; W] { a[at..at + W].try_into().unwrap() };
    let (xi, xj) = ([sl(&x[0], i0), sl(&x[1], i0), sl(&x[2], i0)], [sl(&x[0], j0), sl(&x[1], j0), sl(&x[2], j0)]);
    let (ri, rj) = ([sl(&xr[0], i0), sl(&xr[1], i0), sl(&xr[2], i0)], [sl(&xr[0], j0), sl(&xr[1], j0), sl(&xr[2], j0)]);
    let (vi, vj) = ([sl(&v[0], i0), sl(&v[1], i0), sl(&v[2], i0)], [sl(&v[0], j0), sl(&v[1], j0), sl(&v[2], j0)]);
    let pi: [L; 9] = std::array::from_fn(|q| sl(&pk[q], i0)); let pj: [L; 9] = std::array::from_fn(|q| sl(&pk[q], j0));
    let fi: [L; 9] = std::array::from_fn(|q| sl(&fg[q], i0)); let fj: [L; 9] = std::array::from_fn(|q| sl(&fg[q], j0));
    let (voli, volj, mi, mj) = (sl(vol, i0), sl(vol, j0), sl(mass, i0), sl(mass, j0));
    for l in 0..W {
        let dx = [xj[0][l] - xi[0][l], xj[1][l] - xi[1][l], xj[2][l] - xi[2][l]];
        let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
        let (inv_soft, inv_dir) = (1.0 / (r + 0.1 * h), 1.0 / (r + 0.01 * h));
        let dx0 = [rj[0][l] - ri[0][l], rj[1][l] - ri[1][l], rj[2][l] - ri[2][l]];
        let vol_ij = voli[l] * volj[l] * bond[l];
        let g = [dw * dx0[0], dw * dx0[1], dw * dx0[2]];
        let mut total = [0.0; 3];
        for k in 0..3 { total[k] = -vol_ij * ((pi[3*k][l] + pj[3*k][l]) * g[0] + (pi[3*k+1][l] + pj[3*k+1][l]) * g[1] + (pi[3*k+2][l] + pj[3*k+2][l]) * g[2]); }
        let dv = [vj[0][l] - vi[0][l], vj[1][l] - vi[1][l], vj[2][l] - vi[2][l]];
        let mu = h * (dx[0] * dv[0] + dx[1] * dv[1] + dx[2] * dv[2]) * inv_soft * inv_soft;
        let pressure = -(c.q1 * c.c0 + c.q2 * mu.abs()) * mu / c.rho;
        let m = bond[l] * (mi[l] * mj[l]) * pressure * dw * r0 * inv_dir;
        let visc = [m * dx[0], m * dx[1], m * dx[2]];
        let mut proj = 0.0;
        for k in 0..3 {
            let pred = (fi[3*k][l] + fj[3*k][l]) * 0.5 * dx0[0] + (fi[3*k+1][l] + fj[3*k+1][l]) * 0.5 * dx0[1] + (fi[3*k+2][l] + fj[3*k+2][l]) * 0.5 * dx0[2];
            proj += (pred - dx[k]) * dx[k];
        }
        let p = (proj * inv_soft).max(-0.1 * r).min(0.1 * r);
        let mh = -c.alpha * c.e * vol_ij * hw * 0.5 * p * inv_dir;
        let hg = [mh * dx[0], mh * dx[1], mh * dx[2]];
        for a in 0..3 { out[a][l] = total[a] + visc[a] + hg[a]; out[3 + a][l] = visc[a]; out[6 + a][l] = hg[a]; }
    }
    out
}

#[inline(always)]
fn pair_c(c: &Consts, ti: &Tile, tj: &Tile, dw: f64, r0: f64, hw: f64, bond: L) -> [L; 9] {
    let h = c.h;
    let mut out = [[0.0; W]; 9];
    for l in 0..W {
        let dx = [tj.x[0][l] - ti.x[0][l], tj.x[1][l] - ti.x[1][l], tj.x[2][l] - ti.x[2][l]];
        let r = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
        let (inv_soft, inv_dir) = (1.0 / (r + 0.1 * h), 1.0 / (r + 0.01 * h));
        let dx0 = [tj.xr[0][l] - ti.xr[0][l], tj.xr[1][l] - ti.xr[1][l], tj.xr[2][l] - ti.xr[2][l]];
        let vol_ij = ti.vol[l] * tj.vol[l] * bond[l];
        let g = [dw * dx0[0], dw * dx0[1], dw * dx0[2]];
        let (pi, pj) = (&ti.p, &tj.p);
        let mut total = [0.0; 3];
        for k in 0..3 { total[k] = -vol_ij * ((pi[3*k][l] + pj[3*k][l]) * g[0] + (pi[3*k+1][l] + pj[3*k+1][l]) * g[1] + (pi[3*k+2][l] + pj[3*k+2][l]) * g[2]); }
        let dv = [tj.v[0][l] - ti.v[0][l], tj.v[1][l] - ti.v[1][l], tj.v[2][l] - ti.v[2][l]];
        let mu = h * (dx[0] * dv[0] + dx[1] * dv[1] + dx[2] * dv[2]) * inv_soft * inv_soft;
        let pressure = -(c.q1 * c.c0 + c.q2 * mu.abs()) * mu / c.rho;
        let m = bond[l] * (ti.mass[l] * tj.mass[l]) * pressure * dw * r0 * inv_dir;
        let visc = [m * dx[0], m * dx[1], m * dx[2]];
        let (fi, fj) = (&ti.f, &tj.f);
        let mut proj = 0.0;
        for k in 0..3 {
            let pred = (fi[3*k][l] + fj[3*k][l]) * 0.5 * dx0[0] + (fi[3*k+1][l] + fj[3*k+1][l]) * 0.5 * dx0[1] + (fi[3*k+2][l] + fj[3*k+2][l]) * 0.5 * dx0[2];
            proj += (pred - dx[k]) * dx[k];
        }
        let p = (proj * inv_soft).max(-0.1 * r).min(0.1 * r);
        let mh = -c.alpha * c.e * vol_ij * hw * 0.5 * p * inv_dir;
        let hg = [mh * dx[0], mh * dx[1], mh * dx[2]];
        for a in 0..3 { out[a][l] = total[a] + visc[a] + hg[a]; out[3 + a][l] = visc[a]; out[6 + a][l] = hg[a]; }
    }
    out
}

#[inline(never)]
fn run_c(c: &Consts, q: usize, ns: usize, nt: usize, tiles: &[Tile], cbond: &[L], offs: &[(i64, i64, i64, usize)], slot_dwr: &[f64], slot_r0: &[f64], slot_hw: &[f64], out_c: &mut [[L; 9]]) {
        for t0 in 0..q {
            let ti = tiles[t0];
            let mut own = [[0.0f64; W]; 9];
            for s in 0..ns {
                let bond = cbond[s * nt + t0];
                if bond == [0.0; W] { continue; }
                let tj = t0 + offs[s].3;
                let f = pair_c(c, &ti, &tiles[tj], slot_dwr[s], slot_r0[s], slot_hw[s], bond);
                let o = &mut out_c[tj];
                for k in 0..9 { for l in 0..W { own[k][l] += f[k][l]; o[k][l] -= f[k][l]; } }
            }
            for k in 0..9 { for l in 0..W { out_c[t0][k][l] += own[k][l]; } }
        }
}

#[inline(never)]
fn run_a(c: &Consts, n: usize, row_start: &[usize], bonds: &[f64], partner: &[u32], dwr: &[f64], r0v: &[f64], hw: &[f64], pos: &[V3], vel: &[V3], reference: &[V3], fgrad: &[M3], pk1: &[M3], vol: &[f64], mass: &[f64], out_a: &mut [M3]) {
        for i in 0..n {
            let mut own = out_a[i];
            for k in row_start[i]..row_start[i + 1] {
                let bond = bonds[k]; if bond == 0.0 { continue; }
                let j = partner[k] as usize;
                let f = pair_a(c, i, j, dwr[k], r0v[k], hw[k], bond, pos, vel, reference, fgrad, pk1, vol, mass);
                for a in 0..3 { for b in 0..3 { own[a][b] += f[a][b]; out_a[j][a][b] -= f[a][b]; } }
            }
            out_a[i] = own;
        }
}
