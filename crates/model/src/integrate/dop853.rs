//! Dormand-Prince 8(5,3): the 12-stage 8th-order method of P. J. Prince & J. R.
//! Dormand, "High order embedded Runge-Kutta formulae", J. Comput. Appl. Math. 7 (1981)
//! 67-75, with the error estimate of orders 5 and 3 and the 7th-order continuous
//! extension (three more stages) of E. Hairer, S. P. Norsett, G. Wanner, *Solving
//! Ordinary Differential Equations I*, 2nd ed., Springer 1993, sec. II.10, as in their
//! code `dop853.f` (coefficients from there, `contd8`, and the step control).
//!
//! Twelve right-hand sides per accepted step (eleven stages plus f at the new point,
//! which is evaluated only on acceptance), three more when the continuous extension is
//! needed. Its stability region reaches about 6.0 along the imaginary axis (1.0 for
//! 5(4)), which is what matters for the weakly damped surface modes of the drill-string
//! model, just left of that axis: at the stability limit there it needs 1.6 times fewer
//! right-hand sides than 5(4) (`stability_reach_along_the_imaginary_axis` below).
//!
//! The continuous extension costs three stages, so it is built only where it is needed
//! in full (events, trajectory samples); for the switching inputs of a system with
//! [`super::Observables`] the same extension comes from the observables chain on every
//! step (module `reduced`).

// The tableau is given with the digits of dop853.f.
#![allow(clippy::excessive_precision, clippy::unreadable_literal)]

use super::{all_finite, reduced, Core, Options, Scheme, System};

const C2: f64 = 0.526001519587677318785587544488e-01;
const C3: f64 = 0.789002279381515978178381316732e-01;
const C4: f64 = 0.118350341907227396726757197510e+00;
const C5: f64 = 0.281649658092772603273242802490e+00;
const C6: f64 = 0.333333333333333333333333333333e+00;
const C7: f64 = 0.25e+00;
const C8: f64 = 0.307692307692307692307692307692e+00;
const C9: f64 = 0.651282051282051282051282051282e+00;
const C10: f64 = 0.6e+00;
const C11: f64 = 0.857142857142857142857142857142e+00;
pub(super) const C14: f64 = 0.1e+00;
pub(super) const C15: f64 = 0.2e+00;
pub(super) const C16: f64 = 0.777777777777777777777777777778e+00;

const B1: f64 = 5.42937341165687622380535766363e-2;
const B6: f64 = 4.45031289275240888144113950566e0;
const B7: f64 = 1.89151789931450038304281599044e0;
const B8: f64 = -5.8012039600105847814672114227e0;
const B9: f64 = 3.1116436695781989440891606237e-1;
const B10: f64 = -1.52160949662516078556178806805e-1;
const B11: f64 = 2.01365400804030348374776537501e-1;
const B12: f64 = 4.47106157277725905176885569043e-2;

const BHH1: f64 = 0.244094488188976377952755905512e+00;
const BHH2: f64 = 0.733846688281611857341361741547e+00;
const BHH3: f64 = 0.220588235294117647058823529412e-01;

const ER1: f64 = 0.1312004499419488073250102996e-01;
const ER6: f64 = -0.1225156446376204440720569753e+01;
const ER7: f64 = -0.4957589496572501915214079952e+00;
const ER8: f64 = 0.1664377182454986536961530415e+01;
const ER9: f64 = -0.3503288487499736816886487290e+00;
const ER10: f64 = 0.3341791187130174790297318841e+00;
const ER11: f64 = 0.8192320648511571246570742613e-01;
const ER12: f64 = -0.2235530786388629525884427845e-01;

const A21: f64 = 5.26001519587677318785587544488e-2;
const A31: f64 = 1.97250569845378994544595329183e-2;
const A32: f64 = 5.91751709536136983633785987549e-2;
const A41: f64 = 2.95875854768068491816892993775e-2;
const A43: f64 = 8.87627564304205475450678981324e-2;
const A51: f64 = 2.41365134159266685502369798665e-1;
const A53: f64 = -8.84549479328286085344864962717e-1;
const A54: f64 = 9.24834003261792003115737966543e-1;
const A61: f64 = 3.7037037037037037037037037037e-2;
const A64: f64 = 1.70828608729473871279604482173e-1;
const A65: f64 = 1.25467687566822425016691814123e-1;
const A71: f64 = 3.7109375e-2;
const A74: f64 = 1.70252211019544039314978060272e-1;
const A75: f64 = 6.02165389804559606850219397283e-2;
const A76: f64 = -1.7578125e-2;
const A81: f64 = 3.70920001185047927108779319836e-2;
const A84: f64 = 1.70383925712239993810214054705e-1;
const A85: f64 = 1.07262030446373284651809199168e-1;
const A86: f64 = -1.53194377486244017527936158236e-2;
const A87: f64 = 8.27378916381402288758473766002e-3;
const A91: f64 = 6.24110958716075717114429577812e-1;
const A94: f64 = -3.36089262944694129406857109825e0;
const A95: f64 = -8.68219346841726006818189891453e-1;
const A96: f64 = 2.75920996994467083049415600797e1;
const A97: f64 = 2.01540675504778934086186788979e1;
const A98: f64 = -4.34898841810699588477366255144e1;
const A101: f64 = 4.77662536438264365890433908527e-1;
const A104: f64 = -2.48811461997166764192642586468e0;
const A105: f64 = -5.90290826836842996371446475743e-1;
const A106: f64 = 2.12300514481811942347288949897e1;
const A107: f64 = 1.52792336328824235832596922938e1;
const A108: f64 = -3.32882109689848629194453265587e1;
const A109: f64 = -2.03312017085086261358222928593e-2;
const A111: f64 = -9.3714243008598732571704021658e-1;
const A114: f64 = 5.18637242884406370830023853209e0;
const A115: f64 = 1.09143734899672957818500254654e0;
const A116: f64 = -8.14978701074692612513997267357e0;
const A117: f64 = -1.85200656599969598641566180701e1;
const A118: f64 = 2.27394870993505042818970056734e1;
const A119: f64 = 2.49360555267965238987089396762e0;
const A1110: f64 = -3.0467644718982195003823669022e0;
const A121: f64 = 2.27331014751653820792359768449e0;
const A124: f64 = -1.05344954667372501984066689879e1;
const A125: f64 = -2.00087205822486249909675718444e0;
const A126: f64 = -1.79589318631187989172765950534e1;
const A127: f64 = 2.79488845294199600508499808837e1;
const A128: f64 = -2.85899827713502369474065508674e0;
const A129: f64 = -8.87285693353062954433549289258e0;
const A1210: f64 = 1.23605671757943030647266201528e1;
const A1211: f64 = 6.43392746015763530355970484046e-1;

pub(super) const A141: f64 = 5.61675022830479523392909219681e-2;
pub(super) const A147: f64 = 2.53500210216624811088794765333e-1;
pub(super) const A148: f64 = -2.46239037470802489917441475441e-1;
pub(super) const A149: f64 = -1.24191423263816360469010140626e-1;
pub(super) const A1410: f64 = 1.5329179827876569731206322685e-1;
pub(super) const A1411: f64 = 8.20105229563468988491666602057e-3;
pub(super) const A1412: f64 = 7.56789766054569976138603589584e-3;
pub(super) const A1413: f64 = -8.298e-3;
pub(super) const A151: f64 = 3.18346481635021405060768473261e-2;
pub(super) const A156: f64 = 2.83009096723667755288322961402e-2;
pub(super) const A157: f64 = 5.35419883074385676223797384372e-2;
pub(super) const A158: f64 = -5.49237485713909884646569340306e-2;
pub(super) const A1511: f64 = -1.08347328697249322858509316994e-4;
pub(super) const A1512: f64 = 3.82571090835658412954920192323e-4;
pub(super) const A1513: f64 = -3.40465008687404560802977114492e-4;
pub(super) const A1514: f64 = 1.41312443674632500278074618366e-1;
pub(super) const A161: f64 = -4.28896301583791923408573538692e-1;
pub(super) const A166: f64 = -4.69762141536116384314449447206e0;
pub(super) const A167: f64 = 7.68342119606259904184240953878e0;
pub(super) const A168: f64 = 4.06898981839711007970213554331e0;
pub(super) const A169: f64 = 3.56727187455281109270669543021e-1;
pub(super) const A1613: f64 = -1.39902416515901462129418009734e-3;
pub(super) const A1614: f64 = 2.9475147891527723389556272149e0;
pub(super) const A1615: f64 = -9.15095847217987001081870187138e0;

/// Dense-output weights `d_{m j}` (m = 4..7 gives r5..r8) for the stages
/// j = 1, 6, 7, .., 16, in that order.
pub(super) const D: [[f64; 12]; 4] = [
    [
        -0.84289382761090128651353491142e+01,
        0.56671495351937776962531783590e+00,
        -0.30689499459498916912797304727e+01,
        0.23846676565120698287728149680e+01,
        0.21170345824450282767155149946e+01,
        -0.87139158377797299206789907490e+00,
        0.22404374302607882758541771650e+01,
        0.63157877876946881815570249290e+00,
        -0.88990336451333310820698117400e-01,
        0.18148505520854727256656404962e+02,
        -0.91946323924783554000451984436e+01,
        -0.44360363875948939664310572000e+01,
    ],
    [
        0.10427508642579134603413151009e+02,
        0.24228349177525818288430175319e+03,
        0.16520045171727028198505394887e+03,
        -0.37454675472269020279518312152e+03,
        -0.22113666853125306036270938578e+02,
        0.77334326684722638389603898808e+01,
        -0.30674084731089398182061213626e+02,
        -0.93321305264302278729567221706e+01,
        0.15697238121770843886131091075e+02,
        -0.31139403219565177677282850411e+02,
        -0.93529243588444783865713862664e+01,
        0.35816841486394083752465898540e+02,
    ],
    [
        0.19985053242002433820987653617e+02,
        -0.38703730874935176555105901742e+03,
        -0.18917813819516756882830838328e+03,
        0.52780815920542364900561016686e+03,
        -0.11573902539959630126141871134e+02,
        0.68812326946963000169666922661e+01,
        -0.10006050966910838403183860980e+01,
        0.77771377980534432092869265740e+00,
        -0.27782057523535084065932004339e+01,
        -0.60196695231264120758267380846e+02,
        0.84320405506677161018159903784e+02,
        0.11992291136182789328035130030e+02,
    ],
    [
        -0.25693933462703749003312586129e+02,
        -0.15418974869023643374053993627e+03,
        -0.23152937917604549567536039109e+03,
        0.35763911791061412378285349910e+03,
        0.93405324183624310003907691704e+02,
        -0.37458323136451633156875139351e+02,
        0.10409964950896230045147246184e+03,
        0.29840293426660503123344363579e+02,
        -0.43533456590011143754432175058e+02,
        0.96324553959188282948394950600e+02,
        -0.39177261675615439165231486172e+02,
        -0.14972683625798562581422125276e+03,
    ],
];

/// The stage buffers of 8(5,3); `k[j]` holds stage `j + 2` for j = 0..10 (stages
/// 2..12), then stages 14, 15, 16. Stage 13 (f at the new point, FSAL) is the core's
/// `k_end`.
#[derive(Debug, Clone)]
pub(super) struct Dop853 {
    k: [Vec<f64>; 14],
    /// The 8th-order increment `sum b_j k_j` (units of y per s).
    bk: Vec<f64>,
    /// Squared scaled 3rd-order error estimates of the last attempt.
    err3_sq: Vec<f64>,
    /// The dense-output weights transposed ([`reduced::DT`]), as run-time data.
    dt: [[f64; 4]; 12],
}

impl Dop853 {
    pub(super) fn new(dim: usize) -> Self {
        let z = || vec![0.0; dim];
        Dop853 {
            k: std::array::from_fn(|_| z()),
            bk: z(),
            err3_sq: z(),
            dt: reduced::DT,
        }
    }
}

/// `ys = y + h * sum_j a_j k_j` over the stage slices given (each of length n), in the
/// order given. Through a local function so that the compiler knows `ys` overlaps no
/// input (`&mut` parameter): otherwise it checks that at run time on every stage,
/// which for the short states here costs about as much as the arithmetic.
macro_rules! stage {
    ($ys:ident, $y:ident, $h:ident, $n:ident; $a0:expr => $k0:ident $(, $a:expr => $k:ident)*) => {{
        // One parameter per stage: that is what tells the compiler they are separate.
        #[inline(always)]
        #[allow(clippy::too_many_arguments)]
        fn combine(ys: &mut [f64], y: &[f64], h: f64, $k0: &[f64] $(, $k: &[f64])*) {
            let n = ys.len();
            let y = &y[..n];
            let $k0 = &$k0[..n];
            $(let $k = &$k[..n];)*
            for i in 0..n {
                ys[i] = y[i] + h * ($a0 * $k0[i] $(+ $a * $k[i])*);
            }
        }
        combine(&mut $ys[..$n], $y, $h, $k0 $(, $k)*);
    }};
}

/// The 8th-order increment `bk = sum b_j k_j` and the new state `yn = y + h bk` over
/// the stages `k1, k6 .. k12`. (A function of its own, as `stage!`, so that the
/// compiler knows that the outputs overlap no input.)
#[inline(always)]
fn solution(bk: &mut [f64], yn: &mut [f64], y: &[f64], h: f64, ks: [&[f64]; 8]) {
    let n = bk.len();
    let (yn, y) = (&mut yn[..n], &y[..n]);
    let [k1, k6, k7, k8, k9, k10, k11, k12] = ks;
    let (k1, k6, k7, k8) = (&k1[..n], &k6[..n], &k7[..n], &k8[..n]);
    let (k9, k10, k11, k12) = (&k9[..n], &k10[..n], &k11[..n], &k12[..n]);
    for i in 0..n {
        bk[i] = B1 * k1[i]
            + B6 * k6[i]
            + B7 * k7[i]
            + B8 * k8[i]
            + B9 * k9[i]
            + B10 * k10[i]
            + B11 * k11[i]
            + B12 * k12[i];
        yn[i] = y[i] + h * bk[i];
    }
}

/// The squared scaled error estimates of orders 5 (`sq5`) and 3 (`sq3`) of the step
/// with increment `bk`, new state `yn` from `y`, per-component atol multipliers
/// `ascale` and tolerances `(atol, rtol)`, over the stages `k1, k6 .. k12`.
#[inline(always)]
fn squared_errors(
    sq5: &mut [f64],
    sq3: &mut [f64],
    (bk, yn, y): (&[f64], &[f64], &[f64]),
    ascale: &[f64],
    (atol, rtol): (f64, f64),
    ks: [&[f64]; 8],
) {
    let n = sq5.len();
    let (sq3, bk, yn, y, ascale) = (&mut sq3[..n], &bk[..n], &yn[..n], &y[..n], &ascale[..n]);
    let [k1, k6, k7, k8, k9, k10, k11, k12] = ks;
    let (k1, k6, k7, k8) = (&k1[..n], &k6[..n], &k7[..n], &k8[..n]);
    let (k9, k10, k11, k12) = (&k9[..n], &k10[..n], &k11[..n], &k12[..n]);
    for i in 0..n {
        let sk = atol * ascale[i] + rtol * y[i].abs().max(yn[i].abs());
        let e3 = bk[i] - BHH1 * k1[i] - BHH2 * k9[i] - BHH3 * k12[i];
        let e5 = ER1 * k1[i]
            + ER6 * k6[i]
            + ER7 * k7[i]
            + ER8 * k8[i]
            + ER9 * k9[i]
            + ER10 * k10[i]
            + ER11 * k11[i]
            + ER12 * k12[i];
        sq3[i] = (e3 / sk) * (e3 / sk);
        sq5[i] = (e5 / sk) * (e5 / sk);
    }
}

impl Scheme for Dop853 {
    const ORDER: f64 = 8.0;
    // dop853.f's controller (safety 0.9, step ratio limited to [1/3, 6]) with its
    // optional PI term switched on, beta = 0.04 as in dopri5.f (dop853.f defaults to
    // 0): at the stability limit of the surface modes pure I control rejects ~10 % of
    // the steps of the reference run (`benches/simulate.rs`), PI control 3 in 21 000.
    const BETA: f64 = 0.04;
    const EXPO1: f64 = 1.0 / 8.0 - 0.04 * 0.2;
    const FACC1: f64 = 1.0 / 0.333;
    const FACC2: f64 = 1.0 / 6.0;
    const RHS_PER_ATTEMPT: u64 = 11;
    const RHS_PER_ACCEPT: u64 = 1;
    const DENSE_RHS: u64 = 3;
    const DEPTH: usize = 6;

    /// Leaves the 8th-order result in `y_new` and returns the error norm of
    /// dop853.f (the 5th-order estimate, damped by the 3rd-order one where that is
    /// large). f at the new point is left for [`Scheme::finish_accepted`].
    #[inline(always)]
    fn attempt<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
        opts: &Options,
    ) -> f64 {
        let n = c.dim;
        let y = &y[..n];
        let k1 = &c.k1[..n];
        let ys = &mut c.ys[..n];
        let [k2, k3, k4, k5, k6, k7, k8, k9, k10, k11, k12, ..] = &mut self.k;
        let (k2, k3, k4, k5) = (&mut k2[..n], &mut k3[..n], &mut k4[..n], &mut k5[..n]);
        stage!(ys, y, h, n; A21 => k1);
        sys.rhs(t + C2 * h, ys, k2);
        stage!(ys, y, h, n; A31 => k1, A32 => k2);
        sys.rhs(t + C3 * h, ys, k3);
        stage!(ys, y, h, n; A41 => k1, A43 => k3);
        sys.rhs(t + C4 * h, ys, k4);
        stage!(ys, y, h, n; A51 => k1, A53 => k3, A54 => k4);
        sys.rhs(t + C5 * h, ys, k5);
        let (k6, k7, k8) = (&mut k6[..n], &mut k7[..n], &mut k8[..n]);
        stage!(ys, y, h, n; A61 => k1, A64 => k4, A65 => k5);
        sys.rhs(t + C6 * h, ys, k6);
        stage!(ys, y, h, n; A71 => k1, A74 => k4, A75 => k5, A76 => k6);
        sys.rhs(t + C7 * h, ys, k7);
        stage!(ys, y, h, n; A81 => k1, A84 => k4, A85 => k5, A86 => k6, A87 => k7);
        sys.rhs(t + C8 * h, ys, k8);
        let (k9, k10, k11, k12) = (&mut k9[..n], &mut k10[..n], &mut k11[..n], &mut k12[..n]);
        stage!(ys, y, h, n; A91 => k1, A94 => k4, A95 => k5, A96 => k6, A97 => k7, A98 => k8);
        sys.rhs(t + C9 * h, ys, k9);
        stage!(ys, y, h, n; A101 => k1, A104 => k4, A105 => k5, A106 => k6, A107 => k7,
            A108 => k8, A109 => k9);
        sys.rhs(t + C10 * h, ys, k10);
        stage!(ys, y, h, n; A111 => k1, A114 => k4, A115 => k5, A116 => k6, A117 => k7,
            A118 => k8, A119 => k9, A1110 => k10);
        sys.rhs(t + C11 * h, ys, k11);
        stage!(ys, y, h, n; A121 => k1, A124 => k4, A125 => k5, A126 => k6, A127 => k7,
            A128 => k8, A129 => k9, A1210 => k10, A1211 => k11);
        sys.rhs(t + h, ys, k12);
        let (bk, yn, ascale) = (&mut self.bk[..n], &mut c.y_new[..n], &c.atol_scale[..n]);
        let (sq5, sq3) = (&mut c.err_sq[..n], &mut self.err3_sq[..n]);
        let ks = [k1, k6, k7, k8, k9, k10, k11, k12];
        solution(bk, yn, y, h, ks);
        let tol = (opts.atol, opts.rtol);
        squared_errors(sq5, sq3, (bk, yn, y), ascale, tol, ks);
        let (mut err5, mut err3) = (0.0, 0.0);
        for i in 0..n {
            err5 += sq5[i];
            err3 += sq3[i];
        }
        let deno = err5 + 0.01 * err3;
        let deno = if deno > 0.0 { deno } else { 1.0 };
        h.abs() * err5 * (1.0 / (n.max(1) as f64 * deno)).sqrt()
    }

    #[inline(always)]
    fn finish_accepted<S: System>(&mut self, c: &mut Core, sys: &S, t_new: f64) {
        sys.rhs(t_new, &c.y_new, &mut c.k_end);
    }

    /// contd8 for the accepted step [t, t_new] of size h (s): three more stages.
    #[inline(always)]
    fn build_dense<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        t_new: f64,
        h: f64,
        y: &[f64],
    ) {
        let n = c.dim;
        let y = &y[..n];
        let (k1, k13) = (&c.k1[..n], &c.k_end[..n]);
        let ys = &mut c.ys[..n];
        let [_, _, _, _, k6, k7, k8, k9, k10, k11, k12, k14, k15, k16] = &mut self.k;
        let (k6, k7, k8, k9) = (&k6[..n], &k7[..n], &k8[..n], &k9[..n]);
        let (k10, k11, k12) = (&k10[..n], &k11[..n], &k12[..n]);
        let (k14, k15, k16) = (&mut k14[..n], &mut k15[..n], &mut k16[..n]);
        stage!(ys, y, h, n; A141 => k1, A147 => k7, A148 => k8, A149 => k9, A1410 => k10,
            A1411 => k11, A1412 => k12, A1413 => k13);
        sys.rhs(t + C14 * h, ys, k14);
        stage!(ys, y, h, n; A151 => k1, A156 => k6, A157 => k7, A158 => k8, A1511 => k11,
            A1512 => k12, A1513 => k13, A1514 => k14);
        sys.rhs(t + C15 * h, ys, k15);
        stage!(ys, y, h, n; A161 => k1, A166 => k6, A167 => k7, A168 => k8, A169 => k9,
            A1613 => k13, A1614 => k14, A1615 => k15);
        sys.rhs(t + C16 * h, ys, k16);

        let d = &mut c.dense;
        d.depth = Self::DEPTH;
        d.t0 = t;
        d.t1 = t_new;
        let y_new = &c.y_new[..n];
        let (y0, y1, r2) = (&mut d.y0[..n], &mut d.y1[..n], &mut d.r2[..n]);
        let [r3, r4, r5, r6, r7, r8] = &mut d.r;
        let (r3, r4) = (&mut r3[..n], &mut r4[..n]);
        for i in 0..n {
            let ydiff = y_new[i] - y[i];
            let bspl = h * k1[i] - ydiff;
            y0[i] = y[i];
            y1[i] = y_new[i];
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k13[i] - bspl;
        }
        let ks: [&[f64]; 12] = [k1, k6, k7, k8, k9, k10, k11, k12, k13, k14, k15, k16];
        for (r, dm) in [r5, r6, r7, r8].into_iter().zip(&D) {
            let r = &mut r[..n];
            for i in 0..n {
                let mut s = 0.0;
                for (kj, dj) in ks.iter().zip(dm) {
                    s += dj * kj[i];
                }
                r[i] = h * s;
            }
        }
    }

    /// The rows of the switching inputs: the cubic Hermite part from the step's ends,
    /// `r5 .. r8` from the observables chain.
    #[inline(always)]
    fn switching_rows<S: System>(
        &mut self,
        c: &mut Core,
        sys: &S,
        t: f64,
        h: f64,
        y: &[f64],
    ) -> bool {
        // k14 .. k16 serve as scratch: the full extension overwrites them anyway.
        let [_, _, _, _, k6, k7, k8, k9, k10, k11, k12, _, s15, s16] = &mut self.k;
        let ks = [&k6[..], k7, k8, k9, k10, k11, k12];
        reduced::rows_dop853(c, sys, (t, h), y, ks, [s15, s16], &self.dt)
    }

    fn dense_is_finite(&self, c: &Core) -> bool {
        self.k[11..].iter().all(|k| all_finite(&k[..c.dim]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Row = (f64, &'static [(usize, f64)]);

    /// (c_i, [(j, a_ij)]) for stages 2..16 (stage 13 is f at the new point).
    fn rows() -> Vec<(usize, Row)> {
        vec![
            (2, (C2, &[(1, A21)])),
            (3, (C3, &[(1, A31), (2, A32)])),
            (4, (C4, &[(1, A41), (3, A43)])),
            (5, (C5, &[(1, A51), (3, A53), (4, A54)])),
            (6, (C6, &[(1, A61), (4, A64), (5, A65)])),
            (7, (C7, &[(1, A71), (4, A74), (5, A75), (6, A76)])),
            (8, (C8, &[(1, A81), (4, A84), (5, A85), (6, A86), (7, A87)])),
            (
                9,
                (
                    C9,
                    &[(1, A91), (4, A94), (5, A95), (6, A96), (7, A97), (8, A98)],
                ),
            ),
            (
                10,
                (
                    C10,
                    &[
                        (1, A101),
                        (4, A104),
                        (5, A105),
                        (6, A106),
                        (7, A107),
                        (8, A108),
                        (9, A109),
                    ],
                ),
            ),
            (
                11,
                (
                    C11,
                    &[
                        (1, A111),
                        (4, A114),
                        (5, A115),
                        (6, A116),
                        (7, A117),
                        (8, A118),
                        (9, A119),
                        (10, A1110),
                    ],
                ),
            ),
            (
                12,
                (
                    1.0,
                    &[
                        (1, A121),
                        (4, A124),
                        (5, A125),
                        (6, A126),
                        (7, A127),
                        (8, A128),
                        (9, A129),
                        (10, A1210),
                        (11, A1211),
                    ],
                ),
            ),
            (
                13,
                (
                    1.0,
                    &[
                        (1, B1),
                        (6, B6),
                        (7, B7),
                        (8, B8),
                        (9, B9),
                        (10, B10),
                        (11, B11),
                        (12, B12),
                    ],
                ),
            ),
            (
                14,
                (
                    C14,
                    &[
                        (1, A141),
                        (7, A147),
                        (8, A148),
                        (9, A149),
                        (10, A1410),
                        (11, A1411),
                        (12, A1412),
                        (13, A1413),
                    ],
                ),
            ),
            (
                15,
                (
                    C15,
                    &[
                        (1, A151),
                        (6, A156),
                        (7, A157),
                        (8, A158),
                        (11, A1511),
                        (12, A1512),
                        (13, A1513),
                        (14, A1514),
                    ],
                ),
            ),
            (
                16,
                (
                    C16,
                    &[
                        (1, A161),
                        (6, A166),
                        (7, A167),
                        (8, A168),
                        (9, A169),
                        (13, A1613),
                        (14, A1614),
                        (15, A1615),
                    ],
                ),
            ),
        ]
    }

    /// Row sums equal the nodes; the 8th-order weights integrate c^(q-1) exactly for
    /// q = 1..8; the error weights annihilate constants. A check of the transcription.
    #[test]
    fn tableau_is_consistent() {
        let mut c = [0.0; 17];
        for (i, (ci, row)) in rows() {
            let s: f64 = row.iter().map(|&(_, a)| a).sum();
            assert!((ci - s).abs() < 1e-13, "stage {i}: c = {ci}, row sum = {s}");
            c[i] = ci;
        }
        let b = [
            (1, B1),
            (6, B6),
            (7, B7),
            (8, B8),
            (9, B9),
            (10, B10),
            (11, B11),
            (12, B12),
        ];
        for q in 1..=8 {
            let s: f64 = b.iter().map(|&(j, bj)| bj * c[j].powi(q - 1)).sum();
            assert!((s - 1.0 / q as f64).abs() < 1e-13, "q = {q}: {s}");
        }
        let e: f64 = [ER1, ER6, ER7, ER8, ER9, ER10, ER11, ER12].iter().sum();
        assert!(e.abs() < 1e-13, "5th-order error weights sum to {e}");
        let e3 = 1.0 - BHH1 - BHH2 - BHH3;
        assert!(e3.abs() < 1e-14, "3rd-order error weights sum to {e3}");
    }

    /// The stability function R(z) of the 8th-order solution agrees with exp(z) to
    /// O(z^9), and along the imaginary axis the region reaches about 6.0 (5(4): about
    /// 1.0, and 1.9 at the 90.6 degrees of the fastest NW2013 surface modes at N = 16).
    #[test]
    fn stability_reach_along_the_imaginary_axis() {
        let stage_rows = rows();
        let r = |zr: f64, zi: f64| -> (f64, f64) {
            // k_i = z (1 + sum_j a_ij k_j), for the scalar test equation.
            let mut k = [(0.0f64, 0.0f64); 17];
            k[1] = (zr, zi);
            for (i, (_, row)) in &stage_rows {
                if *i > 13 {
                    break;
                }
                let (mut sr, mut si) = (1.0, 0.0);
                for &(j, a) in row.iter() {
                    sr += a * k[j].0;
                    si += a * k[j].1;
                }
                if *i == 13 {
                    return (sr, si);
                }
                k[*i] = (zr * sr - zi * si, zr * si + zi * sr);
            }
            unreachable!()
        };
        for z in [0.05f64, 0.1] {
            let (re, im) = r(0.0, z);
            let (er, ei) = (z.cos(), z.sin());
            let d = (re - er).hypot(im - ei);
            // Local error ~ z^9 / 9! times a small constant.
            assert!(d < z.powi(9) / 362880.0 * 10.0 + 1e-15, "z = {z}: {d}");
        }
        let reach = |angle_deg: f64| {
            let (c, s) = (angle_deg.to_radians().cos(), angle_deg.to_radians().sin());
            let mut last = 0.0;
            let mut x: f64 = 0.0;
            while x < 10.0 {
                x += 1e-3;
                let (a, b) = r(x * c, x * s);
                if a.hypot(b) <= 1.0 + 1e-12 {
                    last = x;
                } else if x > 0.5 {
                    break;
                }
            }
            last
        };
        let imag = reach(90.0);
        assert!(
            (5.9..6.1).contains(&imag),
            "reach on the imaginary axis {imag}"
        );
        let nw = reach(90.64);
        assert!(nw > 6.0, "reach at 90.64 deg {nw}");
    }
}
