use drillsweep_model::boundary::*;
use drillsweep_model::stability::*;
use drillsweep_model::*;
use std::sync::Arc;
fn main() {
    let g = Arc::new(Galerkin::new(16));
    let mut ws = Workspace::new(16);
    let opts = BoundaryOptions { w0_range: (10e3, 100e3), scan: 60, stability: StabilityOptions::default(), residual_tol: 1e-12 };
    let base = Params::default();
    let mut prev: Option<BoundaryPoint> = None;
    let t = std::time::Instant::now();
    let mut total = 0;
    for k in 0..400 {
        let om = 1.0 + 39.0 * k as f64 / 399.0;
        let pts = hopf_points(&base, om, &g, &mut ws, &opts);
        total += pts.len();
        if (80..115).contains(&k) && k % 3 == 0 { for p in &pts { println!("{om:.3}: w0 {:.2} omega {:.4} {} {} res {:.1e} it {}", p.w0, p.omega, p.kind.as_str(), p.direction.as_str(), p.residual, p.iterations); } }
        let c = critical(&pts).copied();
        if let (Some(a), Some(b)) = (prev, c) { if lobe_changes(&a, &b) { let dh = double_hopf(&base, &a, &b, 1e-10); println!("lobe change {:.3}->{:.3}: {:?}", a.omega0, b.omega0, dh.map(|d| (d.omega0, d.w0, d.omega, d.omega2, d.residual))); } }
        prev = c;
    }
    println!("{total} points in {:?}", t.elapsed());
}
