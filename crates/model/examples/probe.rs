use drillsweep_model::stability::*;
use drillsweep_model::*;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|s| s.parse().unwrap())
        .collect();
    let (w0, om, n) = (args[0], args[1], args[2] as usize);
    let mut p = Params {
        w0,
        omega0: om,
        ..Params::default()
    };
    if args.len() > 3 {
        p.kappa = args[3];
    }
    let m = Model::with_modes(p, n).unwrap();
    let mut ws = Workspace::new(n);
    let s = ws.analyze(&m, &StabilityOptions::default());
    println!("{:?}", s);
    for r in ws.roots() {
        println!(
            "{:>12.6} {:>12.6}  gal {:>14.9} {:>14.9} ver {} err {:.2e} res {:.1e} {:?}",
            r.re, r.im, r.galerkin_re, r.galerkin_im, r.verified, r.error, r.residual, r.kind
        );
    }
}
