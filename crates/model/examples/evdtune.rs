use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
use faer::{Col, Mat, Par, Spec};
use drillsweep_model::*;
use std::time::Instant;
fn main() {
    for &n in &[16usize, 64] {
    let m = Model::with_modes(Params::default(), n).unwrap();
    let dim = n + 4;
    let mut jac = Mat::<f64>::zeros(dim, dim);
    let u = m.steady_state();
    m.jacobian(Phase::Cutting, &u, |i, j, v| jac[(i, j)] = v);
    for bt in [75usize, 60, 40, 30, 20] {
        let mut params: Spec<EvdParams, f64> = Default::default();
        params.schur.blocking_threshold = bt;
        let req = evd::evd_scratch::<f64>(dim, ComputeEigenvectors::No, ComputeEigenvectors::Yes, Par::Seq, params);
        let mut mem = MemBuffer::new(req);
        let (mut sr, mut si) = (Col::<f64>::zeros(dim), Col::<f64>::zeros(dim));
        let mut vecs = Mat::<f64>::zeros(dim, dim);
        let mut best = f64::MAX;
        for _ in 0..9 {
            let t = Instant::now();
            let it = 20000 / (n*n);
            for _ in 0..it {
                let stack = MemStack::new(&mut mem);
                evd::evd_real(jac.as_ref(), sr.as_diagonal_mut(), si.as_diagonal_mut(), None, Some(vecs.as_mut()), Par::Seq, stack, params).unwrap();
            }
            best = best.min(t.elapsed().as_secs_f64()*1e6/it as f64);
        }
        println!("N={n} bt={bt}: {best:.1} us");
    }
    }
}
