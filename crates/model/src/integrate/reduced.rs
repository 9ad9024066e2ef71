//! The 7th-order continuous extension of 8(5,3) for the switching inputs, from the
//! system's chain of [`Observables`] instead of three more right-hand sides.
//!
//! `contd8` needs the stages `k14, k15, k16` at the states
//! `ys_s = y + h sum_j a_sj k_j`, which involve the earlier extra stages. Seen through the
//! observables `o = L y` (linear), `L ys14 = L (y + h sum_{j <= 13} a_14j k_j)` is known
//! exactly from the step's stages; the chain property gives `L k14` on the direct
//! components and the functionals `l_1 .. l_{L-1}` ([`System::observable_rhs`]). Then
//! `L ys15 = L (y + h sum_{j <= 13} a_15j k_j) + h a_15,14 L k14` is known on
//! `l_1 .. l_{L-1}`, which gives `L k15` on `l_1 .. l_{L-2}`, and `L ys16` on
//! `l_1 .. l_{L-2}` gives `L k16` on the direct components: with `L = 3` levels every
//! direct component of `k14, k15, k16` is known, hence the rows `r5 .. r8` of the
//! switching inputs (`r_k = h sum_j D_kj k_j`). Exact up to rounding: the stage
//! combinations are formed in f64 as in the full extension, the functionals are dot
//! products of length `len`. Cost per step: three stage combinations of the state (as
//! the full extension forms them), six dot products and three reduced right-hand sides,
//! instead of three right-hand sides (for the drill string at N = 16 about a fifth).

use super::dop853::{
    A141, A1410, A1411, A1412, A1413, A147, A148, A149, A151, A1511, A1512, A1513, A1514, A156,
    A157, A158, A161, A1613, A1614, A1615, A166, A167, A168, A169, C14, C15, C16, D,
};
use super::{Core, Observables, System, LEVELS_DOP853, MAX_DIRECT, MAX_LEVELS};
use crate::events::ROW;

/// Entries of an observables vector.
const WIDTH: usize = MAX_DIRECT + MAX_LEVELS;

/// Whether `o` can serve the switching inputs `inputs` of a state of dimension `dim`.
pub(super) fn usable(o: &Observables, dim: usize, inputs: &[usize]) -> bool {
    let levels = o.levels();
    o.len > 0
        && o.direct.len() <= MAX_DIRECT
        && (LEVELS_DOP853..=MAX_LEVELS).contains(&levels)
        && o.weights.len() == levels * o.len
        && o.start + o.len <= dim
        && o.direct.iter().all(|&j| j < dim)
        && inputs.iter().all(|i| o.direct.contains(i))
}

/// The functionals of the observables re-laid for [`rows_dop853`]: over the whole state
/// of dimension `dim`, in chunks of four positions, the [`LEVELS_DOP853`] functionals'
/// four weights of each chunk in a row (`chunk c, level l, lane m` at `12 c + 4 l + m`),
/// zero outside the span.
pub(super) fn interleave(o: &Observables, dim: usize, out: &mut Vec<f64>) {
    let chunks = dim.div_ceil(4);
    out.clear();
    out.resize(chunks * 4 * LEVELS_DOP853, 0.0);
    for l in 0..LEVELS_DOP853 {
        for i in 0..o.len {
            let p = o.start + i;
            out[(p / 4) * 4 * LEVELS_DOP853 + 4 * l + p % 4] = o.weights[l * o.len + i];
        }
    }
}

/// `acc + w * x`, lane by lane.
#[inline(always)]
fn lanes(acc: [f64; 4], w: [f64; 4], x: [f64; 4]) -> [f64; 4] {
    [
        acc[0] + w[0] * x[0],
        acc[1] + w[1] * x[1],
        acc[2] + w[2] * x[2],
        acc[3] + w[3] * x[3],
    ]
}

/// The weights of level `l` in an interleaved chunk.
#[inline(always)]
fn level(wc: &[f64; 12], l: usize) -> [f64; 4] {
    [wc[4 * l], wc[4 * l + 1], wc[4 * l + 2], wc[4 * l + 3]]
}

/// `(a0 + a1) + (a2 + a3)`: the fixed order in which the lanes of a functional add up.
#[inline(always)]
fn total(a: &[f64; 4]) -> f64 {
    (a[0] + a[1]) + (a[2] + a[3])
}

/// `D` transposed: `DT[j]` holds the weights of stage j in `r5 .. r8`, so that the four
/// rows of one component are one vector operation per stage.
pub(super) const DT: [[f64; 4]; 12] = {
    let mut t = [[0.0; 4]; 12];
    let mut j = 0;
    while j < 12 {
        let mut m = 0;
        while m < 4 {
            t[j][m] = D[m][j];
            m += 1;
        }
        j += 1;
    }
    t
};

/// The three stage states without the extra stages' own terms, in one pass: `ys = y +
/// h * (sum a_j k_j)` over `k1, k6 .. k13`, the sum as a tree (a short dependency chain:
/// this is on the critical path of every step). A function of its own so that the
/// compiler knows that the outputs overlap no input.
#[inline(always)]
fn stage_states([s14, s15, s16]: [&mut [f64]; 3], y: &[f64], h: f64, ks: [&[f64]; 9]) {
    let n = s14.len();
    let (s15, s16, y) = (&mut s15[..n], &mut s16[..n], &y[..n]);
    let [k1, k6, k7, k8, k9, k10, k11, k12, k13] = ks;
    let (k1, k6, k7, k8, k9) = (&k1[..n], &k6[..n], &k7[..n], &k8[..n], &k9[..n]);
    let (k10, k11, k12, k13) = (&k10[..n], &k11[..n], &k12[..n], &k13[..n]);
    for i in 0..n {
        s14[i] = y[i]
            + h * (((A141 * k1[i] + A147 * k7[i]) + (A148 * k8[i] + A149 * k9[i]))
                + ((A1410 * k10[i] + A1411 * k11[i]) + (A1412 * k12[i] + A1413 * k13[i])));
        s15[i] = y[i]
            + h * (((A151 * k1[i] + A156 * k6[i]) + (A157 * k7[i] + A158 * k8[i]))
                + ((A1511 * k11[i] + A1512 * k12[i]) + A1513 * k13[i]));
        s16[i] = y[i]
            + h * (((A161 * k1[i] + A166 * k6[i]) + (A167 * k7[i] + A168 * k8[i]))
                + (A169 * k9[i] + A1613 * k13[i]));
    }
}

/// The switching inputs' rows `[y0, y1, r3, .., r8]` of the accepted step of size `h`
/// (s) from `t` (s) and initial state `y` into `c.rows` (inputs `c.inputs`, at the
/// direct positions `c.input_direct`): the cubic Hermite part from the ends, `r5 .. r8`
/// through the observables chain. `ks` are the stages `k6 .. k12` (k1 and k13 are the
/// core's); `scratch` two state-sized buffers; `dt` is [`DT`] (passed as data so that
/// the compiler keeps the products plain). A non-finite result is caught by the event
/// scan (its error bound sums the magnitudes of every row); false only when the system
/// has no observables (which [`super::step_loop::reducible`] rules out).
#[inline(always)]
pub(super) fn rows_dop853<S: System>(
    c: &mut Core,
    sys: &S,
    (t, h): (f64, f64),
    y: &[f64],
    ks: [&[f64]; 7],
    [s15, s16]: [&mut [f64]; 2],
    dt: &[[f64; 4]; 12],
) -> bool {
    let Some(o) = sys.observables() else {
        return false;
    };
    let n = c.dim;
    let y = &y[..n];
    let (k1, k13) = (&c.k1[..n], &c.k_end[..n]);
    let [k6, k7, k8, k9, k10, k11, k12] = ks;
    let (k6, k7, k8, k9) = (&k6[..n], &k7[..n], &k8[..n], &k9[..n]);
    let (k10, k11, k12) = (&k10[..n], &k11[..n], &k12[..n]);
    let (s14, s15, s16) = (&mut c.ys[..n], &mut s15[..n], &mut s16[..n]);
    stage_states(
        [s14, s15, s16],
        y,
        h,
        [k1, k6, k7, k8, k9, k10, k11, k12, k13],
    );
    let [o14, mut o15, mut o16] = stage_observables(&o, &c.obs_weights, [s14, s15, s16]);
    // Entries past the valid ones stay 0, so the updates below may run over them. The
    // coefficients h a_sj are formed first: the three stages are in sequence on every
    // step, so their chain of dependent operations is kept short.
    let (h1514, h1614, h1615) = (h * A1514, h * A1614, h * A1615);
    let (mut d14, mut d15, mut d16) = ([0.0; WIDTH], [0.0; WIDTH], [0.0; WIDTH]);
    sys.observable_rhs(t + C14 * h, &o14, 3, &mut d14);
    for j in 0..WIDTH {
        o15[j] += h1514 * d14[j];
        o16[j] += h1614 * d14[j];
    }
    sys.observable_rhs(t + C15 * h, &o15, 2, &mut d15);
    for j in 0..WIDTH {
        o16[j] += h1615 * d15[j];
    }
    sys.observable_rhs(t + C16 * h, &o16, 1, &mut d16);

    let y_new = &c.y_new[..n];
    let stages = [k1, k6, k7, k8, k9, k10, k11, k12, k13];
    let inputs = (&c.inputs[..], &c.input_direct[..]);
    fill_rows(
        &mut c.rows,
        inputs,
        (y, y_new, h),
        stages,
        [&d14, &d15, &d16],
        dt,
    );
    // A non-finite row shows in the event scan's error bound, which is checked there.
    true
}

/// The observables of the three extra stage states `[s14, s15, s16]` (`l_1 .. l_3`,
/// `l_1, l_2` and `l_1` valid, after the direct components), from the interleaved
/// functionals `w` of [`interleave`].
#[inline(always)]
fn stage_observables(
    o: &Observables,
    w: &[f64],
    [s14, s15, s16]: [&[f64]; 3],
) -> [[f64; WIDTH]; 3] {
    // Their functionals: l_1..l_3 of ys14, l_1, l_2 of ys15, l_1 of ys16 (weights zero
    // outside the span), four positions at a time. Each functional sums four lanes (lane
    // m takes the positions i = m mod 4, in order), so every vector width gives the
    // same bits.
    let (mut a14, mut a15, mut a16) = ([[0.0f64; 4]; 3], [[0.0f64; 4]; 2], [0.0f64; 4]);
    let (x14, r14) = s14.as_chunks::<4>();
    let (x15, r15) = s15.as_chunks::<4>();
    let (x16, r16) = s16.as_chunks::<4>();
    let (wz, _) = w.as_chunks::<12>();
    for (((&v14, &v15), &v16), wc) in x14.iter().zip(x15).zip(x16).zip(wz) {
        let (w1, w2, w3) = (level(wc, 0), level(wc, 1), level(wc, 2));
        a14 = [
            lanes(a14[0], w1, v14),
            lanes(a14[1], w2, v14),
            lanes(a14[2], w3, v14),
        ];
        a15 = [lanes(a15[0], w1, v15), lanes(a15[1], w2, v15)];
        a16 = lanes(a16, w1, v16);
    }
    if !r14.is_empty() {
        let wc = &wz[x14.len()];
        let pad = |r: &[f64]| {
            let mut v = [0.0; 4];
            v[..r.len()].copy_from_slice(r);
            v
        };
        let (v14, v15, v16) = (pad(r14), pad(r15), pad(r16));
        let (w1, w2, w3) = (level(wc, 0), level(wc, 1), level(wc, 2));
        a14 = [
            lanes(a14[0], w1, v14),
            lanes(a14[1], w2, v14),
            lanes(a14[2], w3, v14),
        ];
        a15 = [lanes(a15[0], w1, v15), lanes(a15[1], w2, v15)];
        a16 = lanes(a16, w1, v16);
    }
    let nd = o.direct.len();
    let (mut o14, mut o15, mut o16) = ([0.0; WIDTH], [0.0; WIDTH], [0.0; WIDTH]);
    for k in 0..nd {
        let j = o.direct[k];
        (o14[k], o15[k], o16[k]) = (s14[j], s15[j], s16[j]);
    }
    (o14[nd], o14[nd + 1], o14[nd + 2]) = (total(&a14[0]), total(&a14[1]), total(&a14[2]));
    (o15[nd], o15[nd + 1]) = (total(&a15[0]), total(&a15[1]));
    o16[nd] = total(&a16);
    [o14, o15, o16]
}

/// The rows `[y0, y1, r3, .., r8]` of the switching inputs `inputs` (at the direct
/// positions `input_direct`) of the step of size `h` (s) from `y` to `y_new`: the
/// cubic Hermite part from the ends, `r5 .. r8` from the nine known `stages`
/// (`k1, k6 .. k13`) and the observables' derivatives `d` at the stages 14 to 16.
#[inline(always)]
fn fill_rows(
    rows: &mut [[f64; ROW]],
    (inputs, input_direct): (&[usize], &[usize]),
    (y, y_new, h): (&[f64], &[f64], f64),
    stages: [&[f64]; 9],
    d: [&[f64; WIDTH]; 3],
    dt: &[[f64; 4]; 12],
) {
    let n = y.len();
    let [k1, k6, k7, k8, k9, k10, k11, k12, k13] = stages;
    let [d14, d15, d16] = d;
    for ((row, &i), &p) in rows.iter_mut().zip(inputs).zip(input_direct) {
        // One check for all the slices of length n below.
        assert!(i < n && p < WIDTH);
        let kv = [
            k1[i], k6[i], k7[i], k8[i], k9[i], k10[i], k11[i], k12[i], k13[i],
        ];
        // r_m = h sum_j D_mj k_j: the nine known stages in a tree of partial sums, then
        // k14, k15 and last k16, whose chain is the longest (this is on the critical
        // path of every step).
        let part = |j0: usize, j1: usize| {
            let mut s = [0.0f64; 4];
            for j in j0..j1 {
                s = lanes(s, dt[j], [kv[j]; 4]);
            }
            s
        };
        let (a, b, e) = (part(0, 4), part(4, 9), lanes([0.0; 4], dt[9], [d14[p]; 4]));
        let known = [
            (a[0] + b[0]) + e[0],
            (a[1] + b[1]) + e[1],
            (a[2] + b[2]) + e[2],
            (a[3] + b[3]) + e[3],
        ];
        let k15 = lanes(known, dt[10], [d15[p]; 4]);
        let s = lanes(k15, dt[11], [d16[p]; 4]);
        let ydiff = y_new[i] - y[i];
        let bspl = h * k1[i] - ydiff;
        *row = [
            y[i],
            y_new[i],
            bspl,
            ydiff - h * k13[i] - bspl,
            h * s[0],
            h * s[1],
            h * s[2],
            h * s[3],
        ];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interleaved_weights_put_each_functional_at_its_positions() {
        for (start, len, dim) in [(0usize, 3usize, 3usize), (4, 16, 20), (2, 5, 9), (5, 7, 12)] {
            let w: Vec<f64> = (0..3 * len).map(|i| 1.0 + i as f64).collect();
            let o = Observables {
                direct: &[0],
                start,
                len,
                weights: &w,
            };
            let mut il = Vec::new();
            interleave(&o, dim, &mut il);
            assert_eq!(il.len(), dim.div_ceil(4) * 12);
            for p in 0..dim {
                for l in 0..3 {
                    let got = il[(p / 4) * 12 + 4 * l + p % 4];
                    let want = if (start..start + len).contains(&p) {
                        w[l * len + p - start]
                    } else {
                        0.0
                    };
                    assert_eq!(got, want, "p {p} l {l}");
                }
            }
        }
    }
}
